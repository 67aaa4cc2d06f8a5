"""Builds the revreplay wheel from this source tree's CMake build (pyproject.toml says how to run
it). The package is what CMake assembles in <build>/python/revreplay (the pure-Python files, the
stubs, py.typed, _version.py and the compiled _core); this script only brings that target up to
date and copies it into the wheel, which is tagged for this interpreter and platform.

REVREPLAY_BUILD_DIR: a CMake build directory to use (configured if it is not); default a fresh
one under the temporary directory. setuptools' own build files go there too, so the source tree
is left as it was.
"""
import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile

from setuptools import Distribution, setup
from setuptools.command.build_py import build_py

HERE = os.path.dirname(os.path.abspath(__file__))


def version():
    with open(os.path.join(HERE, "CMakeLists.txt")) as f:
        m = re.search(r"project\(revreplay VERSION ([0-9.]+)", f.read())
    return m.group(1)


def cmake_dir():
    d = os.environ.get("REVREPLAY_BUILD_DIR")
    return os.path.abspath(d) if d else os.path.join(tempfile.gettempdir(), "revreplay-pip-%s-py%d%d" % (
        version(), *sys.version_info[:2]))


class CMakeBuild(build_py):
    """build_py: the revreplay_python target of CMake, then its package directory."""

    def run(self):
        build = cmake_dir()
        if not os.path.isfile(os.path.join(build, "CMakeCache.txt")):
            subprocess.check_call(["cmake", "-S", HERE, "-B", build, "-DCMAKE_BUILD_TYPE=Release",
                                   "-DPython3_EXECUTABLE=" + sys.executable])
        subprocess.check_call(["cmake", "--build", build, "--target", "revreplay_python", "-j", str(os.cpu_count() or 1)])
        src = os.path.join(build, "python", "revreplay")
        if not glob.glob(os.path.join(src, "_core*.so")):
            raise SystemExit("setup.py: no compiled core in %s after the build" % src)
        dst = os.path.join(self.build_lib, "revreplay")
        os.makedirs(dst, exist_ok=True)
        for f in os.listdir(src):
            if f.endswith((".py", ".pyi", ".so")) or f == "py.typed":
                shutil.copy2(os.path.join(src, f), dst)


class BinaryDistribution(Distribution):
    def has_ext_modules(self):  # the wheel holds a compiled module: tag it for this platform
        return True

    def has_pure_modules(self):  # (so that `build` runs build_py, which brings the package)
        return True


work = os.path.join(cmake_dir(), "setuptools")
os.makedirs(work, exist_ok=True)
setup(version=version(), packages=[], cmdclass={"build_py": CMakeBuild}, distclass=BinaryDistribution,
      options={"build": {"build_base": os.path.join(work, "build")}, "egg_info": {"egg_base": work}})
