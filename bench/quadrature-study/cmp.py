import sys
import os; exec(open(os.path.join(os.path.dirname(__file__), 'common.py')).read())
P,C=load(sys.argv[1]); e=np.abs(P-P5)/P5
print(f"true max {e.max():.2e} at180 {e[600]:.2e}")
