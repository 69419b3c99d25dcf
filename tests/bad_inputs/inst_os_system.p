(dp0
S'vals'
(S'ls'
ios
system
s.