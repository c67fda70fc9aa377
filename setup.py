"""pip install --no-build-isolation .  builds the fastbsdf Python package with
CMake from this source tree (the module _fastbsdf and the package files of
apps/python), offline: setuptools only drives CMake, which finds Debian's
pybind11, numpy headers and the C++ dependencies (scripts/setup installs them)."""
import os
import pathlib
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = pathlib.Path(__file__).resolve().parent


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = pathlib.Path(self.build_temp).resolve() / "cmake"
        build.mkdir(parents=True, exist_ok=True)
        subprocess.run(["cmake", "-S", str(ROOT), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
                        "-DFASTBSDF_BUILD_TESTS=OFF", f"-DPython_EXECUTABLE={sys.executable}"], check=True)
        jobs = os.environ.get("JOBS", str(os.cpu_count() or 2))
        subprocess.run(["cmake", "--build", str(build), "--target", "_fastbsdf", "-j", jobs], check=True)
        built = next((build / "python" / "fastbsdf").glob("_fastbsdf*.so"))
        target = pathlib.Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(built, target)


setup(
    name="fastbsdf",
    version="0.1.0",
    description="BSDFs of complex fenestration systems, compatible with Radiance and WINDOW",
    packages=["fastbsdf"],
    package_dir={"fastbsdf": "apps/python/fastbsdf"},
    ext_modules=[Extension("fastbsdf._fastbsdf", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    install_requires=["numpy"],
    python_requires=">=3.9",
    zip_safe=False,
)
