"""classify.py OUT.wav [REF_A.wav REF_B.wav]: which of the two instances is in the master mix.
Least squares master ~ a*A + b*B over the export's length; prints a, b, the residual, and per-instance verdict."""
import sys, numpy as np, soundfile as sf
out = sys.argv[1]
ra = sys.argv[2] if len(sys.argv) > 2 else "/tmp/ardour-study/refs/A.wav"
rb = sys.argv[3] if len(sys.argv) > 3 else "/tmp/ardour-study/refs/B.wav"
y, _ = sf.read(out); A, _ = sf.read(ra); B, _ = sf.read(rb)
n = min(len(y), len(A), len(B)) - 480  # skip the renders' final fade
y, A, B = y[:n].ravel(), A[:n].ravel(), B[:n].ravel()
M = np.stack([A, B], 1)
(a, b), *_ = np.linalg.lstsq(M, y, rcond=None)
res = np.sqrt(np.mean((y - M @ [a, b]) ** 2)) / max(1e-30, np.sqrt(np.mean(y ** 2)))
zeros = int(np.sum(y == 0.0))
v = lambda c: "ok" if abs(c - 1) < 0.05 else ("ZERO" if abs(c) < 0.05 else "odd")
print(f"{out}: a={a:.4f} b={b:.4f} rel_resid={res:.2e} exact_zero_samples={zeros}/{len(y)} max|y-(A+B)|={np.max(np.abs(y-A-B)):.2e} -> A:{v(a)} B:{v(b)}")
