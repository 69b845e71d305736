import os; exec(open(os.path.join(os.path.dirname(__file__), 'common.py')).read())
col=600  # 180 deg
f=F[:,col]
tot=f.sum()*h
for s in [16,8]:
    m=(n-1)//s
    # per coarse interval: fine trapezoid minus coarse trapezoid
    d=np.zeros(m)
    for i in range(m):
        seg=f[i*s:i*s+s+1]
        fine=(seg.sum()-0.5*(seg[0]+seg[-1]))*h
        coarse=0.5*(seg[0]+seg[-1])*s*h
        d[i]=fine-coarse
    a=np.sort(np.abs(d))[::-1]
    c=np.cumsum(a)/a.sum()
    print(f"spacing {s*h:.4f}: intervals {m}; signed sum/total {d.sum()/tot:.2e}, abs sum/total {a.sum()/tot:.2e};"
          f" share of |d| in top 1% {c[m//100]:.2f}, 5% {c[m//20]:.2f}, 20% {c[m//5]:.2f}")
    # signed sum restricted to non-top intervals
    order=np.argsort(-np.abs(d))
    for frac in [0.01,0.05,0.2]:
        k=int(m*frac); rest=np.delete(d,order[:k])
        print(f"   without top {frac:.0%}: signed {rest.sum()/tot:.2e}  abs {np.abs(rest).sum()/tot:.2e}")
