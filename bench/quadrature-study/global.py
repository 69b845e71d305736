# Uniform trapezoid with the global (signed) difference |T_h - T_2h| of the whole integral as its
# estimate (Romberg's first step, nested: T_2h uses every other node of T_h), against the
# 1e-5 build: the estimate, relative to the value, at every angle's max, and the true error.
import os; exec(open(os.path.join(os.path.dirname(__file__), 'common.py')).read())
def trap(step, off=0):
    idx=np.arange(off,n,step); sub=F[idx]
    w=np.ones(len(sub)); w[0]=w[-1]=0.5
    return (w[:,None]*sub).sum(0)*h*step
for s in [2,4,8,16,32]:
    for o in range(min(s,2)):
        T=trap(s,o); T2=trap(2*s,o)
        est=(np.abs(T-T2)/np.abs(T)).max()
        e=err(P_of(T))
        print(f"step {s*h:.5f} offset {o} pts {len(range(o,n,s)):7d} estimate {est:.2e} true max {e[0]:.2e} at180 {e[1]:.2e} bound {'holds' if est>=e[0] else 'FAILS'}")
