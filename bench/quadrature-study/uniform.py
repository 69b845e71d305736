import os; exec(open(os.path.join(os.path.dirname(__file__), 'common.py')).read())
print("ref 1e-4 vs 1e-5:", err(P4))
def trap(step, off=0):
    idx=np.arange(off,n,step); sub=F[idx]
    w=np.ones(len(sub)); w[0]=w[-1]=0.5
    return (w[:,None]*sub).sum(0)*h*step
for s in [1,2,4,8,16,32]:
    print(f"step {s*h:.5f} pts {n//s:7d}", " ".join("%.2e/%.2e"%err(P_of(trap(s,o))) for o in range(min(s,3))))
