(dp0
S'vals'
cbuiltins
eval
(S'1+1'
tRs.