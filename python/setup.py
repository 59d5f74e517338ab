"""`pip install --no-build-isolation ./python`: builds fmp._fmp with CMake for the Python that runs
pip, offline, and installs the fmp package into it (python/README.md).

FMP_BUILD_DIR=DIR reuses an fmp build configured for that Python's ABI (only its fmp_python
target is built); otherwise a build folder build-pythonXY/ beside build/ is configured for it.
"""
import os
import pathlib
import re
import shutil
import subprocess
import sys
import sysconfig

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
VERSION = re.search(r"project\(fmp VERSION ([0-9.]+)", (ROOT / "CMakeLists.txt").read_text()).group(1)


class CMakeBuild(build_ext):
    """Builds the module with fmp's own CMake build instead of setuptools' compiler calls."""

    def build_extension(self, ext):
        build = os.environ.get("FMP_BUILD_DIR")
        if build:
            build = pathlib.Path(build).resolve()
        else:
            build = ROOT / f"build-python{sys.version_info.major}{sys.version_info.minor}"
            subprocess.run(["cmake", "-S", str(ROOT), "-B", str(build), "-G", "Ninja",
                            "-DCMAKE_BUILD_TYPE=Release", f"-DPython_EXECUTABLE={sys.executable}",
                            "-DFMP_BUILD_PYTHON=ON", "-DFMP_BUILD_TESTS=OFF", "-DFMP_BUILD_BENCH=OFF"],
                           check=True)
        subprocess.run(["cmake", "--build", str(build), "--target", "fmp_python", "-j",
                        str(os.cpu_count() or 2)], check=True)
        package = build / "python" / "fmp"
        built = package / ("_fmp" + sysconfig.get_config_var("EXT_SUFFIX"))
        if not built.is_file():
            found = ", ".join(p.name for p in package.glob("_fmp*")) or "nothing"
            raise SystemExit(f"{built}: not built; {build} makes {found} (configured for another Python: "
                             "leave FMP_BUILD_DIR unset to configure a build for this one)")
        target = pathlib.Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built, target)


setup(
    name="fmp",
    version=VERSION,
    description="fmp's robot model, collision checkers and databases on numpy arrays",
    packages=["fmp"],
    ext_modules=[Extension("fmp._fmp", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    install_requires=["numpy"],
    python_requires=">=3.9",
    zip_safe=False,
)
