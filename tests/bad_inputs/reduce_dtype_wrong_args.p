(dp0
S'vals'
cnumpy
dtype
(I1
tRs.