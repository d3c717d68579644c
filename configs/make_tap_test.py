# Synthetic tap test of the two_direction_modes tool point, with a weak cross coupling
# (a tilted principal axis, 5°) and 1% multiplicative noise, 2 Hz resolution, 200–3200 Hz.
import numpy as np
rng = np.random.default_rng(20261214)
f = np.arange(200.0, 3200.0 + 1e-9, 2.0)
w = 2*np.pi*f
def mode(fn, z, k):
    r = w/(2*np.pi*fn); return 1/(k*(1 - r**2 + 2j*z*r))
gx = mode(610, .035, 3.2e7) + mode(1420, .018, 1.1e7)
gy = mode(650, .030, 3.6e7) + mode(1510, .020, 1.3e7)
t = np.deg2rad(5); c, s = np.cos(t), np.sin(t)
R = np.array([[c, -s], [s, c]])
G = np.zeros((f.size, 2, 2), complex); G[:, 0, 0] = gx; G[:, 1, 1] = gy
G = R @ G @ R.T
G *= 1 + 0.01*(rng.standard_normal(G.shape) + 1j*rng.standard_normal(G.shape))
with open("configs/tap_test.csv", "w") as fh:
    fh.write("frequency_hz,xx_re,xx_im,yy_re,yy_im,xy_re,xy_im,yx_re,yx_im\n")
    for i in range(f.size):
        g = G[i]
        fh.write(",".join([f"{f[i]:g}"] + [f"{v:.6e}" for v in (g[0,0].real, g[0,0].imag, g[1,1].real, g[1,1].imag, g[0,1].real, g[0,1].imag, g[1,0].real, g[1,0].imag)]) + "\n")
