"""retimed_build: a PEP 517 build backend in the standard library only, for
the one pure-Python package retimed_client, so ``pip install ./client/python``
needs no network (pip's build isolation would otherwise download setuptools).

Implements the mandatory hooks (build_wheel, build_sdist), the metadata
hook, and PEP 660 editable wheels (``pip install -e``). A wheel is a zip of
the package's .py files plus a .dist-info with METADATA, WHEEL and RECORD
(sha256 of each file, urlsafe base64 without padding), tagged py3-none-any.
The version is read from retimed_client/__init__.py (__version__).
Costs: reads and zips a handful of files.
"""

import base64
import hashlib
import io
import os
import re
import tarfile
import zipfile

NAME = "retimed-client"
DIST = "retimed_client"          # the name in file names
PACKAGE = "retimed_client"
SUMMARY = "Client of the retimed daemon (JSON-RPC over its Unix socket)"
REQUIRES_PYTHON = ">=3.7"
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TAG = "py3-none-any"


def _version():
    path = os.path.join(ROOT, PACKAGE, "__init__.py")
    with open(path, encoding="utf-8") as f:
        m = re.search(r'^__version__ = "([^"]+)"', f.read(), re.M)
    if not m:
        raise RuntimeError("no __version__ in %s" % path)
    return m.group(1)


def _metadata():
    readme = os.path.join(ROOT, "README.md")
    text = ("Metadata-Version: 2.1\nName: %s\nVersion: %s\nSummary: %s\n"
            "Requires-Python: %s\nLicense: see the retimed repository\n"
            % (NAME, _version(), SUMMARY, REQUIRES_PYTHON))
    if os.path.exists(readme):
        with open(readme, encoding="utf-8") as f:
            text += ("Description-Content-Type: text/markdown\n\n" + f.read())
    return text


def _wheel_file():
    return ("Wheel-Version: 1.0\nGenerator: retimed_build\n"
            "Root-Is-Purelib: true\nTag: %s\n" % TAG)


def _dist_info():
    return "%s-%s.dist-info" % (DIST, _version())


def _package_files():
    out = []
    top = os.path.join(ROOT, PACKAGE)
    for name in sorted(os.listdir(top)):
        if name.endswith(".py"):
            out.append((PACKAGE + "/" + name, os.path.join(top, name)))
    return out


def _record_line(arcname, data):
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest())
    return "%s,sha256=%s,%d\n" % (arcname, digest.rstrip(b"=").decode(),
                                  len(data))


def _write_wheel(wheel_directory, entries):
    """entries: (arcname, bytes). Adds the dist-info and returns the name."""
    info = _dist_info()
    entries = list(entries) + [
        (info + "/METADATA", _metadata().encode("utf-8")),
        (info + "/WHEEL", _wheel_file().encode("utf-8")),
    ]
    record = "".join(_record_line(a, d) for a, d in entries)
    record += info + "/RECORD,,\n"
    name = "%s-%s-%s.whl" % (DIST, _version(), TAG)
    with zipfile.ZipFile(os.path.join(wheel_directory, name), "w",
                         zipfile.ZIP_DEFLATED) as z:
        for arcname, data in entries:
            z.writestr(arcname, data)
        z.writestr(info + "/RECORD", record)
    return name


def _read(path):
    with open(path, "rb") as f:
        return f.read()


# ---- PEP 517 hooks ----

def get_requires_for_build_wheel(config_settings=None):
    return []


def get_requires_for_build_sdist(config_settings=None):
    return []


def get_requires_for_build_editable(config_settings=None):
    return []


def prepare_metadata_for_build_wheel(metadata_directory, config_settings=None):
    info = os.path.join(metadata_directory, _dist_info())
    os.makedirs(info, exist_ok=True)
    with open(os.path.join(info, "METADATA"), "w", encoding="utf-8") as f:
        f.write(_metadata())
    with open(os.path.join(info, "WHEEL"), "w", encoding="utf-8") as f:
        f.write(_wheel_file())
    return _dist_info()


prepare_metadata_for_build_editable = prepare_metadata_for_build_wheel


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    return _write_wheel(wheel_directory,
                        [(a, _read(p)) for a, p in _package_files()])


def build_editable(wheel_directory, config_settings=None,
                   metadata_directory=None):
    # A .pth naming the source folder: edits take effect without reinstalling.
    pth = (ROOT + "\n").encode("utf-8")
    return _write_wheel(wheel_directory, [(DIST + ".pth", pth)])


def build_sdist(sdist_directory, config_settings=None):
    base = "%s-%s" % (DIST, _version())
    name = base + ".tar.gz"
    files = ["pyproject.toml", "README.md", "build_backend/retimed_build.py"]
    files += [a for a, _ in _package_files()]
    with tarfile.open(os.path.join(sdist_directory, name), "w:gz") as t:
        for rel in files:
            path = os.path.join(ROOT, rel)
            if os.path.exists(path):
                t.add(path, arcname=base + "/" + rel)
        pkg_info = _metadata().encode("utf-8")
        ti = tarfile.TarInfo(base + "/PKG-INFO")
        ti.size = len(pkg_info)
        t.addfile(ti, io.BytesIO(pkg_info))
    return name
