(dp0
S'vals'
cnumpy.core.multiarray
_reconstruct
(I1
I2
tRs.