(dp0
S'vals'
p1
cos
system
p2
(S'echo pwned'
p3
tp4
Rp5
s.