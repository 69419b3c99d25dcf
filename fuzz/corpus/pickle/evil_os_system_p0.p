(dp0
S'ab'
p1
cos
system
p2
(S'echo owned'
tRs.