#!/usr/bin/env python3
"""The bad-input table (docs/reliability.md), re-tried case by case against the built tools.

Each case builds its malformed input (files from a simulated sweep, or written here), runs one tool, and records the
exit status, the seconds, the number of lines on stderr that are not progress or warnings, and the error line. A case
passes when the tool exits 1 (not a signal, not 0) within the time limit with exactly one error line that
names the file or option, and when no existing output was touched. The time limit is 15 s a case (tool start-up is
~3 s: LibTorch), 30 s for pcl_mesh_render, which re-runs itself under xvfb-run without a display. Prints a Markdown table; exit 1 if any case fails.

  python3 scripts/bad_input_table.py [BUILD_DIR] > table.md     (BUILD_DIR default: build)
"""
import os, re, shutil, struct, subprocess, sys, tempfile, time, zlib

B = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "build")
W = tempfile.mkdtemp(prefix="pns_bad_")
rows, failures = [], 0


def tool(name):
    return os.path.join(B, name)


def write(name, data, mode="w"):
    p = os.path.join(W, name)
    with open(p, mode + ("b" if isinstance(data, bytes) else "")) as f:
        f.write(data)
    return p


def case(what, args, expect, guard=None, limit=15):
    """Runs `args`; `expect` must occur in the error line; `guard` (a path) must keep its bytes."""
    global failures
    before = open(guard, "rb").read() if guard and os.path.exists(guard) else None
    t0 = time.time()
    try:
        p = subprocess.run(args, capture_output=True, text=True, errors="replace", timeout=limit + 60,
                           env=dict(os.environ, OMP_NUM_THREADS="1"))
        rc, err = p.returncode, p.stderr
    except subprocess.TimeoutExpired:
        rc, err = "hang", ""
    secs = time.time() - t0
    lines = [l for l in err.splitlines() if "error" in l.lower() or "terminate" in l or "Assertion" in l
             or "Segmentation" in l or "Check failed" in l or l.startswith("*** ")]
    msg = lines[0] if lines else (err.strip().splitlines() or [""])[-1]
    ok = rc == 1 and len(lines) == 1 and expect in msg and secs <= limit
    if guard is not None:
        after = open(guard, "rb").read() if os.path.exists(guard) else None
        ok = ok and after == before
    failures += not ok
    short = msg.replace("|", "\\|")
    if len(short) > 150:
        short = short[:147] + "..."
    rows.append("| %s | `%s` | %s | %.1f | %s | %s |" % (what, os.path.basename(args[0]), rc, secs, short,
                                                          "ok" if ok else "**FAIL**"))


def mha(path, dims, body=b"", extra=b"", compressed=False, fields=b""):
    h = (b"ObjectType = Image\nNDims = 3\nBinaryData = True\nCompressedData = %s\n" % (b"True" if compressed else b"False")
         + (b"CompressedDataSize = %d\n" % len(body) if compressed else b"") + b"DimSize = " + dims + b"\n"
         + b"ElementType = MET_UCHAR\n" + extra + fields + b"ElementDataFile = LOCAL\n")
    return write(path, h + body)


def main():
    # A small simulated sweep (sphere) and its config: the valid inputs the cases corrupt.
    sim = os.path.join(W, "sim")
    subprocess.run([tool("pcl_us_simulate"), sim, "-phantom", "sphere", "-seed", "1"], check=True, capture_output=True)
    seq, cfg, truth = sim + "/sphere.igs.mha", sim + "/sphere_config.xml", sim + "/sphere_truth.ply"
    out = os.path.join(W, "out.ply")
    kept = write("kept.ply", open(truth, "rb").read())  # an existing output that a failed run must leave as it was

    ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n" \
          "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
    topo = tool("pcl_mesh_topology")
    case("PLY face index beyond the vertices (ASCII)", [topo, write("a.ply", ply + "3 0 1 7\n")], "refers to vertex")
    bply = (b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
            b"element face 1\nproperty list uchar int vertex_indices\nend_header\n" + struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
            + struct.pack("<B3i", 3, 0, 1, 9))
    case("PLY face index beyond the vertices (binary)", [topo, write("b.ply", bply)], "refers to vertex")
    case("truncated PLY", [topo, write("c.ply", ply[:-6])], "truncated")
    case("PLY claiming more elements than it holds", [topo, write("d.ply", ply.replace("vertex 3", "vertex 300") + "3 0 1 2\n")],
         "truncated")
    case("PLY claiming 2^31 vertices", [topo, write("e.ply", ply.replace("vertex 3", "vertex 2147483648") + "3 0 1 2\n")],
         "truncated")
    case("PLY with a negative vertex count", [topo, write("f.ply", ply.replace("vertex 3", "vertex -3") + "3 0 1 2\n")],
         "not a count")
    stl = b"x" * 80 + struct.pack("<I", 2147483648) + b"\0" * 50
    case("binary STL claiming 2^31 triangles", [topo, write("g.stl", stl)], "triangles")
    case("binary STL whose count disagrees with its size", [topo, write("h.stl", b"y" * 80 + struct.pack("<I", 5) + b"\0" * 50)],
         "triangles")
    case("OBJ with `v nan 0 0`", [topo, write("i.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")], "not a finite number")
    case("legacy VTK claiming POLYGONS 1000000000",
         [topo, write("j.vtk", "# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n0 0 0 1 0 0 0 1 0\n"
                               "POLYGONS 1000000000 4000000000\n3 0 1 2\n")], "POLYGONS")
    deep = "<PlusConfiguration>" + "<a>" * 50000 + "</a>" * 50000 + "</PlusConfiguration>"
    case("XML nested 50 000 deep as -config", [tool("pcl_us_reconstruct"), seq, "-config", write("deep.xml", deep), out,
                                               "-method", "iso"], "nested deeper")
    case("a directory as -config", [tool("pcl_us_reconstruct"), seq, "-config", W, out, "-method", "iso"], "not a regular file")
    # Calibration with degenerate poses.
    eye = " ".join(["1", "0", "0", "0", "0", "1", "0", "0", "0", "0", "1", "0", "0", "0", "0", "1"])
    zero = " ".join(["0"] * 16)
    pts = "frame,u,v," + ",".join("p%d" % i for i in range(16)) + "," + ",".join("r%d" % i for i in range(16)) + "\n"
    for f in range(10):
        pts += "%d,%d,%d,%s,%s\n" % (f, 100 + f, 80 + 2 * f, eye.replace(" ", ","), zero.replace(" ", ","))
    init = write("init.xml", open(cfg).read())
    case("plane calibration with a singular ReferenceToTracker",
         [tool("pcl_us_calibrate"), "-mode", "plane", "-points", write("sing.csv", pts), "-init", init], "not a rigid transform")
    same = pts.replace(zero.replace(" ", ","), eye.replace(" ", ","))
    case("plane calibration, every frame in one pose",
         [tool("pcl_us_calibrate"), "-mode", "plane", "-points", write("same.csv", same), "-init", init,
          "-o", os.path.join(W, "never.xml")], "degenerate")
    # Options.
    rec = tool("pcl_us_reconstruct")
    case("-method iso -sigma 1e6", [rec, seq, "-config", cfg, out, "-method", "iso", "-sigma", "1e6"], "-sigma")
    dist = tool("pcl_mesh_distance")
    case("pcl_mesh_distance -samples -5", [dist, truth, truth, "-samples", "-5"], "-samples")
    case("pcl_mesh_distance -repeats 100000", [dist, truth, truth, "-repeats", "100000"], "-repeats")
    case("-knn 2147483647", [tool("pcl_neural_surface"), write("c.xyz", "0 0 0\n1 0 0\n0 1 0\n0 0 1\n"), out, "-knn", "2147483647"],
         "-knn")
    case("-threads 100000", [tool("pcl_neural_surface"), os.path.join(W, "c.xyz"), out, "-threads", "100000"], "-threads")
    case("-hidden_width 1e6", [tool("pcl_neural_surface"), os.path.join(W, "c.xyz"), out, "-hidden_width", "1e6"], "-hidden_width")
    case("pcl_mesh_curvature -radii 1e9", [tool("pcl_mesh_curvature"), truth, "-radii", "1e9"], "-radii")
    case("pcl_mesh_render -size 100000,100000", [tool("pcl_mesh_render"), truth, os.path.join(W, "p.png"), "-size", "100000,100000"],
         "-size", limit=30)  # it re-runs itself under xvfb-run on a machine without a display
    case("pcl_us_simulate -drop 1", [tool("pcl_us_simulate"), os.path.join(W, "sim2"), "-drop", "1"], "-drop")
    case("an unknown option", [rec, seq, "-config", cfg, out, "-bogus", "1"], "-bogus")
    # Clouds.
    case("cloud at +-1e9 mm", [tool("pcl_iso_surface"), write("far.xyz", "1e9 1e9 1e9\n-1e9 -1e9 -1e9\n0 0 0\n"), out],
         "lie on one line")
    case("PCD claiming 1e9 points", [tool("pcl_neural_surface"), write("big.pcd", "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\n"
                                                                            "TYPE F F F\nCOUNT 1 1 1\nWIDTH 1000000000\nHEIGHT 1\n"
                                                                            "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1000000000\nDATA binary\n"
                                                                            + "\0" * 24), out], "more than the file holds")
    normals = "".join("%g %g %g %g %g %g\n" % (x, y, z, x, y, z) for x in range(-3, 4) for y in range(-3, 4) for z in (0, 1))
    case("a normal of zero length", [tool("pcl_neural_surface"), write("zero_normal.xyz", "0 0 0 0 0 0\n" + normals), out],
         "normals are of zero length")
    case("xyz whose later line lacks its normal", [tool("pcl_neural_surface"), write("short_normal.xyz", normals + "1 2 3\n"), out],
         "is not 'x y z nx ny nz'")
    # Fields.
    # A small field to corrupt: a few training steps on the sphere's truth vertices.
    model = os.path.join(W, "field.nsdf")
    subprocess.run([tool("pcl_neural_surface"), truth, os.path.join(W, "f.ply"), "-preset", "small_network", "-iterations", "5",
                    "-resolution", "16", "-save_model", model], check=True, capture_output=True)
    field = open(model, "rb").read()
    if field:
        text = field.decode("latin-1")
        for w in ("100000", "1000000000", "0", "-7"):
            bad = text.replace("hidden_width 128", "hidden_width " + w, 1).encode("latin-1")
            case(".nsdf whose header says width %s" % w, [tool("pcl_neural_surface"), "-load_model", write("w%s.nsdf" % w, bad), out],
                 "truncated" if w in ("100000", "1000000000") else "hidden_width")
    # The same for a grid field (the CPU default's): its node counts.
    gmodel = os.path.join(W, "grid.nsdf")
    subprocess.run([tool("pcl_neural_surface"), truth, os.path.join(W, "g.ply"), "-preset", "grid", "-iterations", "5",
                    "-resolution", "16", "-save_model", gmodel], check=True, capture_output=True)
    gtext = open(gmodel, "rb").read().decode("latin-1")
    nx = re.search(r"grid_nx (\d+)", gtext)
    if nx:
        for w in ("100000000", "0", "-7"):
            bad = gtext.replace(nx.group(0), "grid_nx " + w, 1).encode("latin-1")
            case(".nsdf grid whose header says grid_nx %s" % w, [tool("pcl_neural_surface"), "-load_model",
                                                               write("g%s.nsdf" % w, bad), out],
                 "more bytes than the file holds" if w == "100000000" else "grid_nx")
    # Sequences.
    case("MHA with a huge DimSize and compressed data", [rec, mha("h.mha", b"60000 60000 1000", zlib.compress(b"\0" * 100), compressed=True),
                                                         "-config", cfg, out], "more than")
    case("MHA DimSize 4611686018427387906 4 57", [rec, mha("w.mha", b"4611686018427387906 4 57", b"\0" * 100), "-config", cfg, out],
         "invalid DimSize")
    case("MHA header with a NUL byte", [rec, mha("n.mha", b"2 2 1", b"\0" * 4, extra=b"Foo = a\0b\n"), "-config", cfg, out], "NUL")
    case("a frame index with text", [rec, mha("t.mha", b"2 2 1", b"\0" * 4, fields=b"Seq_Frame00x1_ProbeToTrackerTransform = " + eye.encode() + b"\n"),
                                     "-config", cfg, out], ":")
    case("a 20-digit frame index", [rec, mha("d.mha", b"2 2 1", b"\0" * 4,
                                             fields=b"Seq_Frame12345678901234567890_ProbeToTrackerTransform = " + eye.encode() + b"\n"),
                                    "-config", cfg, out], "beyond the")
    far = eye.split()
    far[3] = "1e12"
    case("a pose translated 1e12 mm", [rec, mha("far.mha", b"2 2 1", b"\0" * 4,
                                               fields=b"Seq_Frame0000_ProbeToTrackerTransform = " + " ".join(far).encode() + b"\n"),
                                      "-config", cfg, out], "beyond any tracker")
    # Odd frames moved 10 m: the warning names them; the grid is too large: an error (not 2.8 GB and a genus-5 mesh).
    txt = open(seq, "rb").read()
    hdr_end = txt.index(b"ElementDataFile = LOCAL\n")
    lines, k = txt[:hdr_end].split(b"\n"), 0
    for i, l in enumerate(lines):
        if b"_ProbeToTrackerTransform =" in l:
            if k % 2:
                key, vals = l.split(b" = ")
                v = vals.split()
                v[3] = b"%.6f" % (float(v[3]) + 10000.0)
                lines[i] = key + b" = " + b" ".join(v)
            k += 1
    jumpy = write("jumpy.igs.mha", b"\n".join(lines) + txt[hdr_end:])
    case("odd frames moved 10 m (reconstruction)", [rec, jumpy, "-config", cfg, out, "-method", "iso"], "more than any ultrasound sweep")
    case("odd frames moved 10 m (self-calibration)", [tool("pcl_us_calibrate"), "-mode", "self", jumpy, "-config", cfg],
         "continuous sweep")
    # An intensity image read as a mask: 16 x 16 frames of 256 grey levels (a B-mode recording), guarded output.
    ramp = bytes(range(256))
    bmode = mha("bmode.mha", b"16 16 2", ramp * 2, fields=b"Seq_Frame0000_ProbeToTrackerTransform = " + eye.encode() +
                b"\nSeq_Frame0001_ProbeToTrackerTransform = " + eye.encode() + b"\n")
    case("a B-mode (intensity) sequence as masks", [rec, bmode, "-config", cfg, kept, "-method", "iso"], "grey levels", guard=kept)
    case("-threshold 300", [rec, seq, "-config", cfg, out, "-threshold", "300"], "-threshold")
    # A mesh phantom that is not a closed, consistently oriented surface.
    tet = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face %d\n" \
          "property list uchar int vertex_indices\nend_header\n0 0 0\n10 0 0\n0 10 0\n0 0 10\n"
    case("an open mesh as -phantom", [tool("pcl_us_simulate"), os.path.join(W, "sim_open"), "-phantom",
                                      write("open.ply", tet % 3 + "3 0 2 1\n3 0 1 3\n3 0 3 2\n")], "the mesh is open")
    case("an inconsistently oriented mesh as -phantom", [tool("pcl_us_simulate"), os.path.join(W, "sim_flip"), "-phantom",
                                      write("flip.ply", tet % 4 + "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 3 2\n")], "inconsistently oriented")
    # Options and configs that were accepted and silently did something else.
    case("-fan nan,...", [rec, seq, "-config", cfg, out, "-fan", "nan,0,10,200,-30,30"], "-fan")
    case("-clip -5,-5,-10,-10", [rec, seq, "-config", cfg, out, "-clip", "-5,-5,-10,-10"], "-clip")
    case("an option given twice", [rec, seq, "-config", cfg, out, "-seed", "1", "-seed", "2"], "given twice")
    case("-json ''", [rec, seq, "-config", cfg, out, "-json", ""], "-json")
    cfg_text = open(cfg).read()
    m = re.search(r'From="Image" To="Probe"[^>]*Matrix="([^"]*)"', cfg_text) or re.search(r'Matrix="([^"]*)"[^>]*From="Image"', cfg_text)
    seventeen = cfg_text.replace(m.group(1), m.group(1) + " 1")
    case("a config matrix of 17 numbers", [rec, seq, "-config", write("c17.xml", seventeen), out], "more than 16 numbers")
    twice = cfg_text.replace("</CoordinateDefinitions>", '<Transform From="Image" To="Probe" Matrix="%s"/></CoordinateDefinitions>' % m.group(1))
    case("two Image-to-Probe transforms in a config", [rec, seq, "-config", write("c2.xml", twice), out], "keep one")
    reverse = cfg_text.replace('From="Image" To="Probe"', 'From="Probe" To="Image"')
    case("ImageToProbe written the other way round", [rec, seq, "-config", write("rev.xml", reverse), out, "-method", "iso"],
         "ImageToProbe")
    # An output that is one of the inputs (the same inode under another name): refused, the input kept.
    seq_copy = write("copy.igs.mha", open(seq, "rb").read())
    case("-save_volume is the input sequence (./ path)", [rec, seq_copy, "-config", cfg, out, "-method", "iso",
                                                           "-save_volume", os.path.join(W, ".", "copy.igs.mha")],
         "one of this run's inputs", guard=seq_copy)
    # Clouds and sweeps no closed surface can be fitted to: refused before any grid, naming the input.
    ball = ["%g %g %g" % (x, y, z) for x in range(-8, 9) for y in range(-8, 9) for z in range(-8, 9) if x*x + y*y + z*z < 64]
    surf = tool("pcl_neural_surface")
    case("a cloud with two points at +-1e30", [surf, write("far30.xyz", "\n".join(ball + ["1e30 1e30 1e30", "-1e30 -1e30 -1e30"]) + "\n"), out],
         "lie far outside the others")
    case("a flat cloud (all z = 0)", [rec, write("flat.xyz", "\n".join("%s 0" % p.rsplit(" ", 1)[0] for p in ball) + "\n"), out],
         "lie in one plane")
    case("a collinear cloud", [surf, write("line.xyz", "\n".join("%d 0 0" % i for i in range(100)) + "\n"), out], "lie on one line")
    seq_bytes = open(seq, "rb").read()
    head_end = seq_bytes.index(b"ElementDataFile = LOCAL\n")
    poses = re.findall(rb"(Seq_Frame\d+_ProbeToTrackerTransform =)([^\n]*)", seq_bytes[:head_end])
    still = re.sub(rb"(Seq_Frame\d+_ProbeToTrackerTransform =)[^\n]*", lambda mm: mm.group(1) + poses[len(poses) // 2][1],
                   seq_bytes[:head_end]) + seq_bytes[head_end:]
    still_seq = write("still.igs.mha", still)
    for method in (["-method", "iso"], ["-preset", "small_network"]):
        case("every frame at one pose (%s)" % " ".join(method), [rec, still_seq, "-config", cfg, out] + method,
             "1 distinct probe pose")
    case("-max_memory_gb below the grid's estimate", [rec, seq, "-config", cfg, out, "-max_memory_gb", "0.001"],
         "more than the memory limit")
    # Outputs.
    side = write("side.pcd", "keep me")
    case("failed run keeps -save_cloud", [rec, write("bad.xyz", "0 0 nan\n"), kept, "-save_cloud", side], ":", guard=side)
    case("failed run keeps the output mesh", [rec, write("bad2.xyz", "0 0 nan\n"), kept], ":", guard=kept)
    case("a directory as the output", [rec, seq, "-config", cfg, W, "-method", "iso"], "is a directory")
    print("| input | tool | exit | s | error line | |")
    print("|---|---|---:|---:|---|---|")
    print("\n".join(rows))
    print("\n%d cases, %d failed (build: %s)" % (len(rows), failures, B))
    shutil.rmtree(W, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
