import os; exec(open(os.path.join(os.path.dirname(__file__), 'common.py')).read())
x0=10.334841824550185
f=F[:,600]; x=x0+h*np.arange(n)
i0=int((150-x0)/h); seg=f[i0:i0+2048]   # x 150..152
print("x from",x[i0])
# local maxima and their prominence
m=(seg[1:-1]>seg[:-2])&(seg[1:-1]>seg[2:])
idx=np.where(m)[0]+1
print("maxima in 2 units of x:",len(idx))
med=np.median(seg)
for i in idx:
    # half width: count points above half max (relative to median baseline)
    pk=seg[i]; half=med+(pk-med)/2
    l=i
    while l>0 and seg[l]>half: l-=1
    r=i
    while r<len(seg)-1 and seg[r]>half: r+=1
    print(f"x={x[i0+i]:.4f} peak/median {pk/med:6.2f} FWHM {(r-l)*h:.4f}")
# spectrum
S=np.abs(np.fft.rfft(f[i0:i0+65536]-f[i0:i0+65536].mean()))**2
fr=np.fft.rfftfreq(65536,h)
c=np.cumsum(S)/S.sum()
for q in [0.5,0.9,0.99,0.999,0.9999]:
    print(f"{q} of power below freq {fr[np.searchsorted(c,q)]:.1f} cycles/unit x (period {1/fr[np.searchsorted(c,q)]:.4f})")
