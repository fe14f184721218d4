#!/usr/bin/python3
"""Writes the fuzzers' seed corpora: small meshes in every format meshsal reads.

    fuzz/make_seeds.py OUT_DIR [--apps DIR]

OUT_DIR/<format>/ gets, for obj, off, ply, stl and om, small meshes that reach the readers' code
paths: a tetrahedron, an octahedron, a 42-vertex icosphere, a quad mesh, a mesh with a boundary,
an isolated vertex, a non-manifold edge, a pentagon, a degenerate face; written with the formats'
variants (OBJ v/vt/vn and negative indices; OFF, COFF, NOFF, comments, OFF BINARY; PLY ascii,
binary little and big endian, extra properties and elements, several index types; STL ascii and
binary). Every file is generated here (no data file is copied). .om seeds are the meshes as the
stages write them: with --apps DIR (a build's apps/ folder) it runs meshsal-describe, -segment,
-saliency and -smooth on the small meshes; fuzz/seeds/om/ holds such files made once, for
machines without a build.
"""
import math
import os
import struct
import subprocess
import sys
import tempfile


# ---- the meshes: (points, faces) with faces as lists of 0-based indices --------------------------

def tetrahedron():
    p = [(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)]
    f = [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]]
    return p, f


def octahedron():
    p = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    f = [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]]
    return p, f


def icosphere42():
    t = (1 + math.sqrt(5)) / 2
    p = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
         (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
         [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
         [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    p = [tuple(c / math.sqrt(sum(x * x for x in q)) for c in q) for q in p]
    mid = {}

    def middle(a, b):
        key = (min(a, b), max(a, b))
        if key not in mid:
            q = [(p[a][i] + p[b][i]) / 2 for i in range(3)]
            n = math.sqrt(sum(x * x for x in q))
            p.append(tuple(x / n for x in q))
            mid[key] = len(p) - 1
        return mid[key]

    g = []
    for a, b, c in f:
        ab, bc, ca = middle(a, b), middle(b, c), middle(c, a)
        g += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
    assert len(p) == 42
    return p, g


def quad_grid(n=3):
    p = [(i / n, j / n, 0.1 * ((i + j) % 2)) for j in range(n + 1) for i in range(n + 1)]
    f = [[j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i + 1, (j + 1) * (n + 1) + i]
         for j in range(n) for i in range(n)]
    return p, f


def open_box():  # a cube without its top: one boundary loop
    p = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
    f = [[0, 3, 2, 1], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]
    return p, f


def isolated_vertex():
    p, f = tetrahedron()
    return p + [(5, 5, 5)], f


def nonmanifold_edge():  # three triangles on the edge 0-1
    p = [(0, 0, 0), (1, 0, 0), (0.5, 1, 0), (0.5, -1, 0), (0.5, 0, 1)]
    f = [[0, 1, 2], [1, 0, 3], [0, 1, 4]]
    return p, f


def pentagon():
    p = [(math.cos(2 * math.pi * k / 5), math.sin(2 * math.pi * k / 5), 0) for k in range(5)]
    return p + [(0, 0, 1)], [[0, 1, 2, 3, 4]] + [[k, 5, (k + 1) % 5] for k in range(5)]


def degenerate():  # a repeated vertex and a repeated face
    p, f = octahedron()
    return p, f + [[0, 0, 1], [0, 2, 4]]


MESHES = {
    "tetra": tetrahedron, "octa": octahedron, "icosphere42": icosphere42, "quads": quad_grid,
    "boundary": open_box, "isolated": isolated_vertex, "nonmanifold": nonmanifold_edge,
    "pentagon": pentagon, "degenerate": degenerate,
}


def triangles(faces):
    return [[f[0], f[k], f[k + 1]] for f in faces for k in range(1, len(f) - 1)]


def normal(p, t):
    a, b, c = (p[i] for i in t)
    u = [b[i] - a[i] for i in range(3)]
    v = [c[i] - a[i] for i in range(3)]
    n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    s = math.sqrt(sum(x * x for x in n)) or 1.0
    return [x / s for x in n]


def num(x):
    return "%.6g" % x if x != 0 else "0"


# ---- writers -------------------------------------------------------------------------------------

def obj(p, f, style):
    out = ["# meshsal fuzz seed\n", "o seed\n"]
    out += ["v %s %s %s\n" % tuple(num(c) for c in q) for q in p]
    if style == "plain":
        out += ["f %s\n" % " ".join(str(i + 1) for i in face) for face in f]
    elif style == "slashes":  # v/vt/vn with texture and normal records
        out += ["vt %s %s\n" % (num(q[0]), num(q[1])) for q in p]
        out += ["vn 0 0 1\n", "g group1\n", "usemtl none\n", "s 1\n"]
        out += ["f %s\n" % " ".join("%d/%d/1" % (i + 1, i + 1) for i in face) for face in f]
    elif style == "negative":  # relative indices, v//vn
        out += ["vn 0 0 1\n"]
        out += ["f %s\n" % " ".join("%d//1" % (i - len(p)) for i in face) for face in f]
    return "".join(out).encode()


def off(p, f, style):
    if style in ("binary", "binary-be"):
        # OFF BINARY: int32 counts, float32 coordinates, faces as a count and indices; as OpenMesh
        # writes it (little endian, no colour count) and as Geomview's spec has it (big endian,
        # each face followed by its colour count)
        o, colours = ("<", b"") if style == "binary" else (">", struct.pack(">i", 0))
        b = b"OFF BINARY\n" + struct.pack(o + "3i", len(p), len(f), 0)
        for q in p:
            b += struct.pack(o + "3f", *q)
        for face in f:
            b += struct.pack(o + "i%di" % len(face), len(face), *face) + colours
        return b
    head = {"plain": "OFF\n", "comments": "OFF\n# meshsal fuzz seed\n",
            "color": "COFF\n", "normal": "NOFF\n"}[style]
    out = [head, "%d %d %d\n" % (len(p), len(f), 0)]
    for k, q in enumerate(p):
        line = " ".join(num(c) for c in q)
        if style == "color":
            line += " %d %d %d 255" % (40 * k % 256, 90, 200)
        if style == "normal":
            line += " 0 0 1"
        out.append(line + "\n")
    for face in f:
        out.append("%d %s\n" % (len(face), " ".join(str(i) for i in face)))
    return "".join(out).encode()


PLY_TYPES = {"char": "b", "uchar": "B", "short": "h", "ushort": "H", "int": "i", "uint": "I",
             "float": "f", "double": "d", "int8": "b", "uint8": "B", "int32": "i", "uint32": "I",
             "float32": "f", "float64": "d"}


def ply(p, f, fmt, style):
    coord = "double" if style == "double" else ("float32" if style == "typed" else "float")
    count_t, index_t = {"plain": ("uchar", "int"), "double": ("uchar", "uint"),
                        "typed": ("uint8", "int32"), "extras": ("uchar", "int")}[style]
    index_name = "vertex_index" if style == "double" else "vertex_indices"
    h = ["ply", "format %s 1.0" % fmt, "comment meshsal fuzz seed"]
    h += ["element vertex %d" % len(p)] + ["property %s %s" % (coord, a) for a in "xyz"]
    if style == "extras":
        h += ["property float nx", "property float ny", "property float nz",
              "property uchar red", "property uchar green", "property uchar blue",
              "property float quality"]
    h += ["element face %d" % len(f), "property list %s %s %s" % (count_t, index_t, index_name)]
    if style == "extras":
        h += ["property uchar red", "element edge 1", "property int vertex1", "property int vertex2"]
    h += ["end_header"]
    head = ("\n".join(h) + "\n").encode()
    vrow = [coord] * 3 + (["float"] * 3 + ["uchar"] * 3 + ["float"] if style == "extras" else [])
    rows = []
    for k, q in enumerate(p):
        vals = list(q) + ([0.0, 0.0, 1.0, k % 256, 128, 255, 0.5] if style == "extras" else [])
        rows.append((vrow, vals))
    for face in f:
        types = [count_t] + [index_t] * len(face) + (["uchar"] if style == "extras" else [])
        rows.append((types, [len(face)] + face + ([7] if style == "extras" else [])))
    if style == "extras":
        rows.append((["int", "int"], [0, 1]))
    if fmt == "ascii":
        body = "".join(" ".join(num(v) if isinstance(v, float) else str(v) for v in vals) + "\n"
                       for _, vals in rows)
        return head + body.encode()
    order = "<" if fmt == "binary_little_endian" else ">"
    body = b"".join(struct.pack(order + "".join(PLY_TYPES[t] for t in types), *vals)
                    for types, vals in rows)
    return head + body


def stl(p, f, style):
    t = triangles(f)
    if style == "ascii":
        out = ["solid seed\n"]
        for tri in t:
            out.append("  facet normal %s %s %s\n    outer loop\n" % tuple(num(c) for c in normal(p, tri)))
            out += ["      vertex %s %s %s\n" % tuple(num(c) for c in p[i]) for i in tri]
            out.append("    endloop\n  endfacet\n")
        out.append("endsolid seed\n")
        return "".join(out).encode()
    b = b"meshsal fuzz seed".ljust(80, b" ") + struct.pack("<I", len(t))
    for tri in t:
        b += struct.pack("<3f", *normal(p, tri))
        for i in tri:
            b += struct.pack("<3f", *p[i])
        b += struct.pack("<H", 0)
    return b


VARIANTS = {
    "obj": [("plain", lambda p, f: obj(p, f, "plain")), ("slashes", lambda p, f: obj(p, f, "slashes")),
            ("negative", lambda p, f: obj(p, f, "negative"))],
    "off": [(s, (lambda s: lambda p, f: off(p, f, s))(s))
            for s in ("plain", "comments", "color", "normal", "binary", "binary-be")],
    "ply": [("%s-%s" % (fmt.replace("binary_", "").replace("_endian", ""), s),
             (lambda fmt, s: lambda p, f: ply(p, f, fmt, s))(fmt, s))
            for fmt in ("ascii", "binary_little_endian", "binary_big_endian")
            for s in ("plain", "double", "typed", "extras")],
    "stl": [("ascii", lambda p, f: stl(p, f, "ascii")), ("binary", lambda p, f: stl(p, f, "binary"))],
}

# Which variants every mesh gets (all of them for the small meshes, fewer for the largest).
FULL = {"tetra", "octa", "quads", "nonmanifold", "degenerate", "pentagon"}


def write(path, data):
    with open(path, "wb") as fh:
        fh.write(data)


def om_seeds(out, apps):
    """The small meshes as each stage writes them (describe, segment, saliency, smooth)."""
    tool = lambda name: os.path.join(apps, "meshsal-" + name)
    if not all(os.access(tool(t), os.X_OK) for t in ("describe", "segment", "saliency", "smooth")):
        print("make_seeds: %s has no meshsal-describe/-segment/-saliency/-smooth: .om seeds only "
              "from fuzz/seeds/om" % apps, file=sys.stderr)
        return 0
    made = 0
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("tetra", "octa", "icosphere42", "quads", "boundary", "isolated", "nonmanifold"):
            p, f = MESHES[name]()
            src = os.path.join(tmp, name + ".obj")
            write(src, obj(p, f, "plain"))
            steps = [("describe", src, []), ("segment", None, ["--segments", "2", "--patches", "6"]),
                     ("saliency", None, []), ("smooth", None, ["--preset", "paper"])]
            prev = src
            for stage, given, opts in steps:
                dst = os.path.join(out, "%s-%s.om" % (name, stage))
                r = subprocess.run([tool(stage), "-q", "-j", "1", given or prev, dst] + opts,
                                   stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
                if r.returncode != 0:  # a stage may refuse a tiny mesh: the earlier files stay
                    break
                made += 1
                prev = dst
    return made


def main(argv):
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if argv else 64
    out = argv[0]
    apps = argv[argv.index("--apps") + 1] if "--apps" in argv else None
    counts = {}
    for fmt, variants in VARIANTS.items():
        d = os.path.join(out, fmt)
        os.makedirs(d, exist_ok=True)
        for name, make in MESHES.items():
            p, f = make()
            chosen = variants if name in FULL else variants[:1] + variants[-1:]
            for vname, writer in chosen:
                write(os.path.join(d, "%s-%s.%s" % (name, vname, fmt)), writer(p, f))
                counts[fmt] = counts.get(fmt, 0) + 1
    om = os.path.join(out, "om")
    os.makedirs(om, exist_ok=True)
    counts["om"] = om_seeds(om, apps) if apps else 0
    print("make_seeds: " + ", ".join("%s %d" % kv for kv in counts.items()) + " files in " + out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
