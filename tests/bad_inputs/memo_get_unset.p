(dp0
S'vals'
g7
s.