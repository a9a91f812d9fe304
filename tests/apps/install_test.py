#!/usr/bin/python3
"""The installed tree, used as a user and a downstream project would (issue 17 item 5;
docs/architecture.md, "Build").

Usage: /usr/bin/python3 tests/apps/install_test.py --build BUILD --source SRC --version X.Y.Z --cmake CMAKE
                        --cxx CXX --generator GEN [--libdir LIB] [--make-program PROG] [--keep]

Installs BUILD with `cmake --install BUILD --prefix PREFIX` into a fresh temporary directory, then:
  - the files are where docs/architecture.md says, and nothing else is: the modules' archives only
    (no test, benchmark or precompiled-header target), with their headers and the CMake package;
  - PREFIX/bin/quadnav --version prints `quadnav X.Y.Z` (and the commit when built in a checkout);
    `quadnav version` names PREFIX/share/quadnav/{tools,web} as the files it uses;
  - from a working directory outside the source and build trees, with QUADNAV_TOOLS_DIR and
    QUADNAV_WEB_DIR unset: PREFIX/bin/quadnav simulate flies a 2-s scenario, report draws it
    with PREFIX's report.py (its line says which script drew it) into report.md and PNGs, and view
    writes the page with the installed viewer and three.js;
  - a downstream CMake project (find_package(quadnav CONFIG REQUIRED), linking quadnav::estimation)
    configures against PREFIX alone, builds, and runs, calling the installed library;
  - with --python 1 (the build has the Python module): PREFIX/lib/python3.X/site-packages/quadnav/
    holds the package, and /usr/bin/python3 imports it from there (outside the trees), flies the
    2-s scenario and estimates it (docs/python.md).
Exit 0 when every check passed, 1 otherwise. The temporary directory is removed unless a check
failed or --keep is given.
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile

# tests/apps/cli_helpers.hpp kTwoSecondFlight.
TWO_SECOND_FLIGHT = """duration_s: 2.0
trajectory:
  waypoints:
    - {t_s: 0.0, x_m: 1.5, y_m: 1.5, z_m: -1.0}
    - {t_s: 2.0, x_m: 2.2, y_m: 1.9, z_m: -1.3}
"""

DOWNSTREAM_CMAKE = """cmake_minimum_required(VERSION 3.25)
project(quadnav_consumer LANGUAGES CXX)
find_package(quadnav 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE quadnav::estimation)
"""

# The observability of the full filter with all six IR rangers at a hover in the room: library code
# of estimation (SVD, Jacobians) and math, through the installed headers.
DOWNSTREAM_MAIN = """#include <cstdio>

#include "quadnav/estimation/observability.hpp"
#include "quadnav/math/rotation.hpp"

int main() {
  namespace est = quadnav::estimation;
  const est::IrMask mask = est::parse_ir_mask("x1,y1,z1");
  est::NavModel::StateVector x = est::NavModel::StateVector::Zero();
  x(est::kNavX) = 2.0;
  x(est::kNavY) = 1.5;
  x(est::kNavZ) = -1.0;
  x(est::kNavPsi) = quadnav::math::deg_to_rad(30.0);
  est::NavModel::InputVector u = est::NavModel::InputVector::Zero();
  u(est::kNavInputAcc + 2) = -9.806;
  const est::ObservabilityReport r = est::full_observability(est::FullSetup{}, x, u, mask);
  std::printf("%s: rank %d of %d\\n", est::ir_mask_name(mask).c_str(), r.rank, r.states);
  return r.states == 15 ? 0 : 1;
}
"""


class Checks:
    def __init__(self):
        self.failed = 0

    def check(self, ok, what):
        print(("ok:     " if ok else "FAILED: ") + what, flush=True)
        if not ok:
            self.failed += 1
        return ok


def run(args, cwd, env=None):
    p = subprocess.run(args, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    return p.returncode, p.stdout


PYTHON_USE = """import quadnav
flight = quadnav.simulate("flight.yaml")
run = quadnav.estimate(flight.sensors, reference=flight.truth, metadata=flight.metadata)
print(quadnav.__file__)
print(len(flight.sensors), len(run.estimate), run.summary["filter"])
"""


def check_python(c, prefix, lib, python_dirs, work):
    """The installed package, imported by /usr/bin/python3 from PREFIX alone."""
    if not c.check(len(python_dirs) == 1, f"{lib}/python3.X/ holds the Python package: {python_dirs}"):
        return
    site = os.path.join(prefix, lib, python_dirs[0], "site-packages")
    package = os.path.join(site, "quadnav")
    files = sorted(os.listdir(package)) if os.path.isdir(package) else []
    c.check("__init__.py" in files and any(re.fullmatch(r"_quadnav\.cpython-.*\.so", f) for f in files),
            f"{package} holds __init__.py and the extension: {files}")
    env = dict(os.environ, PYTHONPATH=site)
    code, out = run(["/usr/bin/python3", "-B", "-c", PYTHON_USE], cwd=work, env=env)
    lines = out.splitlines()
    c.check(code == 0 and len(lines) == 2 and lines[0] == os.path.join(package, "__init__.py")
            and re.fullmatch(r"\d+ \d+ full", lines[1]) is not None,
            f"/usr/bin/python3 imports the installed quadnav, simulates and estimates: {out.strip()!r}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--libdir", default="lib")
    ap.add_argument("--version", required=True)
    ap.add_argument("--cmake", required=True)
    ap.add_argument("--cxx", required=True)
    ap.add_argument("--generator", required=True)
    ap.add_argument("--make-program", default="")
    ap.add_argument("--python", default="0", help="1: the build has the Python module")
    ap.add_argument("--keep", action="store_true")
    a = ap.parse_args()
    c = Checks()
    build = os.path.abspath(a.build)
    tmp = tempfile.mkdtemp(prefix="quadnav_install_")
    prefix = os.path.join(tmp, "prefix")
    # The program's environment: without the overrides of its files' directories.
    env = {k: v for k, v in os.environ.items() if k not in ("QUADNAV_TOOLS_DIR", "QUADNAV_WEB_DIR")}

    code, out = run([a.cmake, "--install", build, "--prefix", prefix], cwd=tmp)
    if not c.check(code == 0, f"cmake --install {build} --prefix {prefix}"):
        print(out)
        return finish(c, tmp, a.keep)

    # What is installed, and where.
    data = os.path.join(prefix, "share", "quadnav")
    expected = ["bin/quadnav", "share/quadnav/tools/report.py", "share/quadnav/tools/atomic_file.py",
                "share/quadnav/tools/plot_sweep.py", "share/quadnav/web/viewer.html", "share/quadnav/web/viewer.js",
                "share/quadnav/configs/scenario.yaml", "share/quadnav/configs/estimate.yaml",
                "include/quadnav/estimation/full_filter.hpp", "include/quadnav/estimation/measurements/ir_range.hpp",
                "include/quadnav/math/rotation.hpp"]
    lib = a.libdir
    expected += [f"{lib}/libquadnav_estimation.a", f"{lib}/libquadnav_io.a", f"{lib}/cmake/quadnav/quadnavConfig.cmake",
                 f"{lib}/cmake/quadnav/quadnavConfigVersion.cmake", f"{lib}/cmake/quadnav/quadnavTargets.cmake"]
    if os.path.isfile(os.path.join(build, "web", "three.module.min.js")):
        expected.append("share/quadnav/web/three.module.min.js")
    missing = [f for f in expected if not os.path.isfile(os.path.join(prefix, f))]
    c.check(not missing, f"installed: {len(expected)} files where expected" + (f"; missing {missing}" if missing else ""))
    libs = sorted(os.listdir(os.path.join(prefix, lib)))
    python_dirs = [f for f in libs if re.fullmatch(r"python3\.\d+", f)] if a.python == "1" else []
    stray = [f for f in libs if f != "cmake" and f not in python_dirs and not re.fullmatch(r"libquadnav_[a-z0-9_]+\.a", f)]
    stray += [f for f in libs if "pch" in f or "test" in f or "bench" in f]
    c.check(not stray and "libquadnav_estimation.a" in libs,
            f"{lib}/ holds the modules' archives only ({len(libs) - 1 - len(python_dirs)})"
            f"{' and the Python package' if python_dirs else ''}{'; also ' + str(stray) if stray else ''}")
    headers = [os.path.join(r, f) for r, _, fs in os.walk(os.path.join(prefix, "include")) for f in fs]
    c.check(all(h.endswith((".hpp", ".h")) for h in headers), f"include/ holds headers only ({len(headers)})")
    with open(os.path.join(prefix, lib, "cmake/quadnav/quadnavTargets.cmake")) as f:
        targets = f.read()
    c.check("-Werror" not in targets and "-Wall" not in targets and "pch" not in targets,
            "the exported targets carry no warning flags and no PCH target")
    c.check(os.path.abspath(a.source) not in targets and build not in targets,
            "the exported targets name no path of the source or build tree")

    exe = os.path.join(prefix, "bin", "quadnav")
    work = os.path.join(tmp, "work")  # outside the source and build trees
    os.makedirs(work)

    code, out = run([exe, "--version"], cwd=work, env=env)
    m = re.fullmatch(r"quadnav (\S+)( \([0-9a-f]{4,40}\))?\n", out)
    c.check(code == 0 and m is not None and m.group(1) == a.version,
            f"quadnav --version exits 0 and prints 'quadnav {a.version}[ (commit)]': {out.strip()!r}")
    code, out = run([exe, "version"], cwd=work, env=env)
    tools_line = f"tools: {os.path.join(data, 'tools')} (installed)"
    web_line = f"web:   {os.path.join(data, 'web')} (installed)"
    c.check(code == 0 and tools_line in out and web_line in out,
            f"quadnav version names the installed tools and web directories:\n{out.rstrip()}")

    with open(os.path.join(work, "flight.yaml"), "w") as f:
        f.write(TWO_SECOND_FLIGHT)
    code, out = run([exe, "simulate", "flight.yaml", "--out", "run"], cwd=work, env=env)
    if not c.check(code == 0 and os.path.isfile(os.path.join(work, "run", "truth.csv")),
                   "installed quadnav simulate flies the 2-s flight"):
        print(out)
        return finish(c, tmp, a.keep)
    code, out = run([exe, "report", "run", "--no-pdf", "--dpi", "40"], cwd=work, env=env)
    script = os.path.join(data, "tools", "report.py")
    c.check(code == 0 and f"(drawn by {script})" in out,
            f"installed quadnav report runs {script}: {out.strip()!r}")
    report_dir = os.path.join(work, "run", "report")
    pngs = [f for f in os.listdir(report_dir) if f.endswith(".png")] if os.path.isdir(report_dir) else []
    c.check(os.path.isfile(os.path.join(report_dir, "report.md")) and len(pngs) >= 3,
            f"report.md and {len(pngs)} PNG figures written")
    code, out = run([exe, "view", "run"], cwd=work, env=env)
    page = os.path.join(work, "run", "view.html")
    size = os.path.getsize(page) if os.path.isfile(page) else 0
    three = "share/quadnav/web/three.module.min.js" in expected
    if three:
        c.check(code == 0 and size > 500_000,
                f"installed quadnav view writes the page with the installed three.js ({size // 1024} kB): {out.strip()!r}")
    else:  # a build without npm: the same message as the build tree's
        c.check(code == 2 and "three.js" in out, f"installed quadnav view, built without npm, says so: {out.strip()!r}")

    if a.python == "1":
        check_python(c, prefix, lib, python_dirs, work)

    # A downstream project: find_package(quadnav) against PREFIX alone (no package registry).
    src = os.path.join(tmp, "consumer")
    os.makedirs(src)
    with open(os.path.join(src, "CMakeLists.txt"), "w") as f:
        f.write(DOWNSTREAM_CMAKE)
    with open(os.path.join(src, "main.cpp"), "w") as f:
        f.write(DOWNSTREAM_MAIN)
    configure = [a.cmake, "-S", src, "-B", os.path.join(src, "build"), "-G", a.generator,
                 f"-DCMAKE_CXX_COMPILER={a.cxx}", f"-DCMAKE_PREFIX_PATH={prefix}",
                 "-DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF", "-DCMAKE_BUILD_TYPE="]
    if a.make_program:
        configure.append(f"-DCMAKE_MAKE_PROGRAM={a.make_program}")
    code, out = run(configure, cwd=src)
    if not c.check(code == 0, "the downstream project configures with find_package(quadnav 0.1 CONFIG REQUIRED)"):
        print(out)
        return finish(c, tmp, a.keep)
    code, out = run([a.cmake, "--build", os.path.join(src, "build")], cwd=src)
    if not c.check(code == 0, "it builds against the installed headers and quadnav::estimation"):
        print(out)
        return finish(c, tmp, a.keep)
    code, out = run([os.path.join(src, "build", "consumer")], cwd=src)
    c.check(code == 0 and re.fullmatch(r"X1-Y1-Z1: rank \d+ of 15\n", out) is not None,
            f"and runs: {out.strip()!r}")
    return finish(c, tmp, a.keep)


def finish(c, tmp, keep):
    if c.failed or keep:
        print(f"kept {tmp}")
    else:
        shutil.rmtree(tmp, ignore_errors=True)
    print("install_test: " + ("OK" if not c.failed else f"{c.failed} check(s) FAILED"))
    return 0 if not c.failed else 1


if __name__ == "__main__":
    sys.exit(main())
