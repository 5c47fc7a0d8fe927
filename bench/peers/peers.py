"""The peers of bench/run: TetGen, Gmsh and our CGAL Mesh_3 driver meshing the same domain at the
same spacing as the generator, each timed as one process, with its vertex count and peak RSS.

Every peer is sized so that its vertex count is close to the generator's seed count at the same
spacing (the factors below are measured on this benchmark's cube): vertices per second then
compare like with like. Each peer writes its vertices (for the quality columns) and as little
else as it allows.
"""

import dataclasses
import json
import os
import shutil
import subprocess
import tempfile
import time

import meshio
import numpy as np

# TetGen refines to a largest tet volume a; its vertex count is about K * volume / a with -q
# (measured: K = 0.34 at 1e5 vertices, 0.31 at 1e6; the surface's share makes the difference).
TETGEN_VERTICES_PER_VOLUME_BOUND = 0.32
# Gmsh's mesh size s gives about 0.65 / s^3 vertices per unit volume (measured at 8e5), the
# generator's spacing g about 0.54 / g^3 seeds: s = (0.65 / 0.54)^(1/3) g = 1.06 g.
GMSH_SIZE_PER_SPACING = 1.06
# Mesh_3's sizes bound circumradii, not edges: its vertex count matches the generator's at sizes
# of about this times g (measured on the cube at 1e5).
MESH3_SIZE_PER_SPACING = 1.13


@dataclasses.dataclass
class Measured:
    """One process: wall seconds, its peak resident set (MiB), its standard output."""
    seconds: float
    peak_rss_mib: float
    stdout: str


def run_measured(command, cwd):
    """Run a command in the folder cwd to its end; raise with its stderr when it fails. (A folder
    of the bench's own: CGAL writes its state to the working folder when an assertion fails.)

    The peak RSS is the process's own, measured by /usr/bin/time, whose child it is: a child of
    this script would report this script's peak instead whenever that was larger (Linux keeps a
    process's peak RSS across fork and exec), e.g. after the quality sub-box of 1e7 seeds.
    """
    # Files, not pipes: a full pipe would block the child.
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err, \
            tempfile.NamedTemporaryFile("r") as peak:
        start = time.perf_counter()
        returncode = subprocess.run(["/usr/bin/time", "-f", "%M", "-o", peak.name, *command], cwd=cwd, stdout=out,
                                    stderr=err).returncode
        seconds = time.perf_counter() - start
        out.seek(0)
        err.seek(0)
        stdout, stderr = out.read(), err.read()
        peak_kib = peak.read().split()
    if returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, command))} failed (exit {returncode}): "
                           f"{stderr.strip()[-2000:] or stdout.strip()[-2000:]}")
    return Measured(seconds, float(peak_kib[-1]) / 1024.0, stdout)


@dataclasses.dataclass
class PeerRun:
    """A peer's mesh of a workload's domain."""
    tool: str            # the tool and how it was sized, for the table
    vertices: int
    seconds: float       # the tool's seconds (see each runner for what they include)
    peak_rss_mib: float
    vertices_file: str   # its vertices as .xyz or .ply, for `wellspaced check`


def installed(tool):
    return shutil.which(tool) is not None


def tetgen_box(lo, hi, vertices_wanted, workdir):
    """TetGen (-pq: a quality tetrahedralization, radius-edge <= 2) of a box's surface with the
    volume bound chosen for about vertices_wanted vertices; it writes its vertices only (-E -F:
    no tets, no faces). Seconds: the whole process."""
    volume = float(np.prod(np.subtract(hi, lo)))
    bound = TETGEN_VERTICES_PER_VOLUME_BOUND * volume / vertices_wanted
    poly = os.path.join(workdir, "box.poly")
    corners = [(x, y, z) for z in (lo[2], hi[2]) for y in (lo[1], hi[1]) for x in (lo[0], hi[0])]
    # Corners numbered from 1 as x fastest, then y, then z; each face a quadrilateral facet.
    faces = [(1, 3, 4, 2), (5, 6, 8, 7), (1, 2, 6, 5), (3, 7, 8, 4), (1, 5, 7, 3), (2, 4, 8, 6)]
    with open(poly, "w") as f:
        f.write(f"{len(corners)} 3 0 0\n")
        f.writelines(f"{i} {x!r} {y!r} {z!r}\n" for i, (x, y, z) in enumerate(corners, 1))
        f.write(f"{len(faces)} 0\n")
        f.writelines(f"1\n4 {a} {b} {c} {d}\n" for a, b, c, d in faces)
        f.write("0\n0\n")
    run = run_measured(["tetgen", "-pqQ", f"-a{bound:.6g}", "-E", "-F", poly], workdir)
    node_file = os.path.join(workdir, "box.1.node")
    with open(node_file) as f:
        count = int(f.readline().split()[0])
    xyz = os.path.join(workdir, "tetgen.xyz")
    # .node rows are "index x y z"; check reads the first three numbers of a line.
    np.savetxt(xyz, np.loadtxt(node_file, skiprows=1, comments="#", max_rows=count)[:, 1:4], fmt="%.17g")
    return PeerRun(f"TetGen -pq -a{bound:.3g}, 1 thread", count, run.seconds, run.peak_rss_mib, xyz)


def gmsh_box(lo, hi, spacing, threads, workdir):
    """Gmsh 3D (HXT, `threads` threads) of a box at mesh size GMSH_SIZE_PER_SPACING * spacing,
    written as binary .msh. Seconds: the whole process."""
    size = GMSH_SIZE_PER_SPACING * spacing
    geo = os.path.join(workdir, "box.geo")
    with open(geo, "w") as f:
        f.write('SetFactory("OpenCASCADE");\n')
        f.write(f"Box(1) = {{{lo[0]!r}, {lo[1]!r}, {lo[2]!r}, {hi[0] - lo[0]!r}, {hi[1] - lo[1]!r}, "
                f"{hi[2] - lo[2]!r}}};\n")
        f.write(f"Mesh.MeshSizeMin = {size!r};\nMesh.MeshSizeMax = {size!r};\n")
    msh = os.path.join(workdir, "box.msh")
    run = run_measured(["gmsh", "-3", "-algo", "hxt", "-nt", str(threads), "-bin", "-format", "msh4",
                        "-o", msh, geo], workdir)
    points = meshio.read(msh).points
    xyz = os.path.join(workdir, "gmsh.xyz")
    np.savetxt(xyz, points, fmt="%.17g")
    return PeerRun(f"Gmsh HXT size {GMSH_SIZE_PER_SPACING:g} g, {threads} threads", len(points), run.seconds,
                   run.peak_rss_mib, xyz)


def mesh3_scene(driver, scene, threads, workdir):
    """Our CGAL Mesh_3 driver on the scene itself (its domain, sizes MESH3_SIZE_PER_SPACING * g(x)).
    Seconds: make_mesh_3's refinement and optimization alone (the driver's loading of the scene,
    building g's distance grid and writing the vertices are not counted)."""
    ply = os.path.join(workdir, "mesh3.ply")
    run = run_measured([driver, scene, "--size-factor", str(MESH3_SIZE_PER_SPACING), "--threads", str(threads),
                        "-o", ply], workdir)
    result = json.loads(run.stdout)
    return PeerRun(f"CGAL Mesh_3 size {MESH3_SIZE_PER_SPACING:g} g, {threads} threads", result["vertices"],
                   result["seconds_refine"] + result["seconds_optimize"], run.peak_rss_mib, ply)
