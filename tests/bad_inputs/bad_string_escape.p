(dp0
S'vals'
S'\x4'
s.