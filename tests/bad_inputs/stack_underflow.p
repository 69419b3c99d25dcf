(dp0
s.