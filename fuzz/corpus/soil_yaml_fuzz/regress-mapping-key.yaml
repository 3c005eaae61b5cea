# 
? gravty: 9.8ª
Y:
  wy: 0
