import sys
import os; exec(open(os.path.join(os.path.dirname(__file__), 'common.py')).read())
cum=None
def block_T(i0,L,s):
    idx=np.arange(i0,i0+L+1,s); sub=F[idx]
    T=(sub.sum(0)-0.5*(sub[0]+sub[-1]))*s*h
    sub2=sub[::2]
    T2=(sub2.sum(0)-0.5*(sub2[0]+sub2[-1]))*2*s*h
    return T, np.abs(T-T2)
def run(L, s0, tol, mode="max"):
    # blocks of L fine steps, initial spacing s0 fine steps
    nb=(n-1)//L
    blocks=[[i*L,L,s0] for i in range(nb)]
    vals=[None]*nb; errs=[None]*nb
    for b in range(nb):
        vals[b],errs[b]=block_T(*blocks[b])
    it=0
    while True:
        V=np.array(vals); E=np.array(errs)
        S=V.sum(0); Et=E.sum(0)
        scale=np.concatenate([S[:601], S[601:]])
        ratio=(Et/scale).max()
        pts=sum(L//bl[2] for bl in blocks)+1
        if ratio<=tol: break
        score=(E/(tol*scale)).max(1)
        for b,bl in enumerate(blocks):
            if bl[2]==1: score[b]=0
        if score.max()==0: break
        cut=0.25*score.max()
        cand=np.argsort(-score)
        cand=[b for b in cand[:max(len(cand)//2,8)] if score[b]>=cut and score[b]>0]
        for b in cand:
            blocks[b][2]//=2
            vals[b],errs[b]=block_T(*blocks[b])
        it+=1
    P=P_of(S)
    e=err(P)
    return pts, ratio, e
tol=float(sys.argv[1]) if len(sys.argv)>1 else 1e-3
for L,s0 in [(16,8),(32,16),(64,32),(128,32),(128,64),(256,64),(512,128)]:
    pts,ratio,e=run(L,s0,tol)
    print(f"block {L*h:.4f} start spacing {s0*h:.4f}: points {pts:7d} estimate {ratio:.2e} true max {e[0]:.2e} at180 {e[1]:.2e}",flush=True)
