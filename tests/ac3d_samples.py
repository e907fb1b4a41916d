"""AC3D text shared by the importer tests: one textured, double-sided quad in a world object."""

AC = """AC3Db
MATERIAL "m" rgb 0.5 0.5 0.5  amb 0.2 0.2 0.2  emis 0 0 0  spec 0 0 0  shi 10  trans 0
OBJECT world
kids 1
OBJECT poly
name "box"
texture "t.png"
numvert 4
0 0 0
10 0 0
10 5 0
0 5 0
numsurf 1
SURF 0x30
mat 0
refs 4
0 0 0
1 1 0
2 1 1
3 0 1
kids 0
"""
