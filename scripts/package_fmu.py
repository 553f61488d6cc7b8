"""Packs one FMU archive: modelDescription.xml, binaries/linux64/<id>.so without its debug info, and
documentation/ (every file of a directory), each entry a regular file with a normal mode (0644, the
binary 0755) and a fixed date, so the archive does not depend on the umask or the clock.

Usage: package_fmu.py MODEL_DESCRIPTION SO MODEL_IDENTIFIER DOC_DIR OUT.fmu
"""

import pathlib
import shutil
import subprocess
import sys
import tempfile
import zipfile

# 1980-01-01, the zip epoch: reproducible archives
DATE = (1980, 1, 1, 0, 0, 0)


def entry(name, mode):
    info = zipfile.ZipInfo(name, date_time=DATE)
    info.create_system = 3  # Unix: external_attr holds st_mode
    info.external_attr = (0o100000 | mode) << 16  # S_IFREG | permission bits
    info.compress_type = zipfile.ZIP_DEFLATED
    return info


def stripped(so, workdir):
    """A copy of the shared library without debug sections (the target/ build keeps them)."""
    out = pathlib.Path(workdir) / pathlib.Path(so).name
    tool = shutil.which("strip") or shutil.which("objcopy")
    if tool is None:
        sys.exit("package_fmu: neither strip nor objcopy is installed (binutils), cannot strip the binary")
    subprocess.run([tool, "--strip-debug", "-o", str(out), str(so)], check=True)
    return out


def main(argv):
    if len(argv) != 5:
        sys.exit(__doc__)
    xml, so, ident, doc_dir, out = argv
    doc_dir = pathlib.Path(doc_dir)
    if not (doc_dir / "index.html").is_file():
        sys.exit(f"package_fmu: {doc_dir / 'index.html'} is missing")
    with tempfile.TemporaryDirectory() as tmp:
        lib = stripped(so, tmp)
        with zipfile.ZipFile(out, "w") as z:
            z.writestr(entry("modelDescription.xml", 0o644), pathlib.Path(xml).read_bytes())
            z.writestr(entry(f"binaries/linux64/{ident}.so", 0o755), lib.read_bytes())
            for f in sorted(p for p in doc_dir.rglob("*") if p.is_file()):
                name = "documentation/" + f.relative_to(doc_dir).as_posix()
                z.writestr(entry(name, 0o644), f.read_bytes())
        size = lib.stat().st_size
    print(f"wrote {out} ({ident}.so {size / 1e6:.2f} MB stripped, {pathlib.Path(so).stat().st_size / 1e6:.2f} MB in target/)")


if __name__ == "__main__":
    main(sys.argv[1:])
