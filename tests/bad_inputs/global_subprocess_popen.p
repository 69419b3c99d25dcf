(dp0
S'vals'
csubprocess
Popen
((lp0
S'ls'
atRs.