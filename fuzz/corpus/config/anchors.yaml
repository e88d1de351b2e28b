a: &x [1, 2.5, -3e2]
b: *x
c: {d: true, e: "str", f: 0x1F}
g: [[1,2],[3]]
