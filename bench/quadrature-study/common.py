import numpy as np
n=346150; h=2**-10
F=np.fromfile('/tmp/glory-integrand.f32',dtype=np.float32).reshape(n,602).astype(np.float64)
def load(p):
    r=np.fromfile(p,dtype=np.float64); return r[:601], r[601]
P5,C5=load('/tmp/ref-1e-5.f64'); P4,C4=load('/tmp/ref-1e-4.f64')
def P_of(sums):  # sums: 602 vector of integrals -> P11
    return 2*np.pi*sums[:601]/sums[601]
def err(P, ref=None):
    ref = P5 if ref is None else ref
    e=np.abs(P-ref)/ref; return e.max(), e[600]
