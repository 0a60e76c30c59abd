"""The wheel's build steps that pyproject.toml cannot say: the version from
the tree's VERSION, the package data copied from the tree's dbc/ and
vehicles/ (one source: nothing is committed twice), and libzmp compiled from
lib/*.c into the package (a platform wheel), so that an install needs no
environment variable and no system library but libinih.  libzmp's MPC
solver is OSQP's generated code: the wheel takes the tree's build/gen/osqp
(what `make` generated from lib/mpc_codegen.py), or generates it itself when
the osqp package is importable where the wheel is built.

ZMPTOOLS_NO_LIBZMP=1 skips the library (make deps' editable install: the tree
has build/lib/libzmp.so)."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
PKG = HERE / "zmptools"
# The tree's data directories that the tools read, and what of each ships.
DATA = {"dbc": "**/*.dbc", "vehicles": "*.ini", "bindings": "*.ini", "scenarios": "*.toml"}


def version() -> str:
    for p in (ROOT / "VERSION", PKG / "VERSION"):   # the tree, or an sdist
        if p.exists():
            return p.read_text().strip()
    raise SystemExit("zmptools: no VERSION file (build from the zmp source tree)")


def copy_data() -> None:
    """Refresh zmptools/data/ (git-ignored) and zmptools/VERSION from the tree
    before setuptools collects the package data."""
    if not (ROOT / "lib" / "include" / "zmp.h").exists():
        return   # an sdist: the copies came with it
    shutil.copyfile(ROOT / "VERSION", PKG / "VERSION")
    dest = PKG / "data"
    shutil.rmtree(dest, ignore_errors=True)
    for kind, pattern in DATA.items():
        for f in sorted((ROOT / kind).glob(pattern)):
            to = dest / kind / f.relative_to(ROOT / kind)
            to.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(f, to)


class BuildPy(build_py):
    def run(self):
        copy_data()
        super().run()


def osqp_dir(tmp: Path) -> Path:
    """The generated OSQP solver: the tree's, else generated into tmp."""
    tree = ROOT / "build" / "gen" / "osqp"
    if (tree / "zmp_mpc_layout.h").exists():
        return tree
    out = tmp / "osqp"
    shutil.rmtree(out, ignore_errors=True)
    r = subprocess.run([sys.executable, str(ROOT / "lib" / "mpc_codegen.py"), str(out)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit("zmptools: libzmp's MPC solver is generated code: run `make` in the "
                         "zmp tree first (build/gen/osqp), or build where the osqp package "
                         f"is installed ({r.stderr.strip().splitlines()[-1:]})")
    return out


class BuildLibzmp(build_ext):
    """libzmp as a plain shared library inside the package (ctypes loads it;
    it is no Python extension module, so it exports no PyInit_)."""

    def build_extension(self, ext):
        gen = osqp_dir(Path(self.build_temp).resolve())
        osqp = sorted(gen.glob("src/*.c")) + sorted(gen.glob("zmp_osqp*_workspace.c"))
        sources = [str(ROOT / s) for s in ext.sources] + [str(p) for p in osqp]
        objs = self.compiler.compile(sources, output_dir=self.build_temp,
                                     include_dirs=[str(ROOT / "lib" / "include"), str(gen),
                                                   str(gen / "inc" / "public"),
                                                   str(gen / "inc" / "private")],
                                     extra_postargs=["-std=c11", "-O2", "-fPIC",
                                                     # exports only ZMP_API, as make's
                                                     "-fvisibility=hidden"])
        out = self.get_ext_fullpath(ext.name)
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        self.compiler.link_shared_object(objs, out, libraries=["inih", "m"],
                                         extra_preargs=["-Wl,-soname,libzmp.so.0"])

    def get_ext_filename(self, ext_name):
        # _libzmp.so, not _libzmp.cpython-311-x86_64-linux-gnu.so: not a module
        return os.path.join(*ext_name.split(".")[:-1], "_libzmp.so")


def lib_sources():
    if not (ROOT / "lib").is_dir():
        raise SystemExit("zmptools: lib/ not found: build the wheel from the zmp source tree")
    return sorted(str(p.relative_to(ROOT)) for p in (ROOT / "lib").glob("*.c"))


copy_data()
NO_LIB = os.environ.get("ZMPTOOLS_NO_LIBZMP") == "1"
setup(version=version(),
      ext_modules=[] if NO_LIB else [Extension("zmptools._libzmp", lib_sources())],
      cmdclass={"build_py": BuildPy, "build_ext": BuildLibzmp})
