#!/usr/bin/env bash
# Make a local base image for deploy/Dockerfile from Debian's packages, for machines that
# cannot pull python:3.12-slim from an image registry:
#   deploy/make_base.sh [IMAGE]            # default localhost/pam-base:3.12
#   docker build --build-arg BASE=localhost/pam-base:3.12 -f deploy/Dockerfile .
#
# What is in it: `debootstrap --variant=minbase` of the host's Debian release, the shared
# libraries its CPython 3.12 links against (found with ldd, mapped to packages with dpkg -S),
# ca-certificates plus the host's CA bundle, and that CPython 3.12 itself copied to
# /usr/local (where python:3.12-slim has it), with pip from its ensurepip.
#
# Why the host's interpreter: Debian ships 3.11 (bookworm) and 3.13 (trixie), never 3.12,
# and no source or build of CPython can be fetched here but Debian's and PyPI's packages.
# The interpreter that bootstrap.sh finds is the one `make test` runs the whole suite on,
# so the image runs exactly the Python the project is tested with; the base is the same
# Debian release as the host, so the interpreter finds the libraries it was built against.
# Runs as root (debootstrap, chroot); ENGINE=docker|podman (default: podman if present).
set -euo pipefail
cd "$(dirname "$0")/.."

IMAGE=${1:-localhost/pam-base:3.12}
ENGINE=${ENGINE:-$(command -v podman >/dev/null && echo podman || echo docker)}
MIRROR=${PAM_DEBIAN_MIRROR:-http://deb.debian.org/debian}
SUITE=${PAM_DEBIAN_SUITE:-$(. /etc/os-release && echo "$VERSION_CODENAME")}

die() { echo "make_base: $*" >&2; exit 2; }
[ "$(id -u)" = 0 ] || die "needs root (debootstrap and chroot)"
command -v debootstrap >/dev/null || die "debootstrap is missing: apt-get install debootstrap"
command -v dpkg >/dev/null || die "the host is not Debian: use the python:3.12-slim base instead"

py=${PAM_PYTHON:-}
if [ -z "$py" ]; then
  for cand in python3.12 /root/.pyenv/versions/3.12.1/bin/python3.12; do
    if "$cand" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 12))' 2>/dev/null; then
      py=$cand; break
    fi
  done
fi
[ -n "$py" ] || die "no Python 3.12 on this host (set PAM_PYTHON=/path/to/python3.12)"
prefix=$("$py" -c 'import sys; print(sys.base_prefix)')
stdlib=$prefix/lib/python3.12
[ -f "$stdlib/os.py" ] || die "$py: no standard library under $stdlib"

# The Debian packages holding the libraries this interpreter loads (tkinter left out).
packages=$(
  for f in "$prefix/bin/python3.12" "$prefix"/lib/libpython3.12*.so* "$stdlib"/lib-dynload/*.so; do
    case $f in *_tkinter*) continue ;; esac
    [ -e "$f" ] && ldd "$f" 2>/dev/null
  done | awk '/=> \// {print $3}' | grep -v "^$prefix/" | sort -u | xargs -r realpath \
    | sort -u | { xargs -r dpkg -S 2>/dev/null || true; } | cut -d: -f1 | sort -u | paste -sd, -
)

work=$(mktemp -d /var/tmp/pam-base.XXXXXX)
trap 'rm -rf "$work"' EXIT
root=$work/root
echo "make_base: debootstrap $SUITE from $MIRROR (+ ${packages:-nothing} ca-certificates)"
debootstrap --variant=minbase --include="ca-certificates${packages:+,$packages}" \
  "$SUITE" "$root" "$MIRROR" >"$work/debootstrap.log" 2>&1 \
  || { tail -n 20 "$work/debootstrap.log" >&2; die "debootstrap failed"; }

echo "make_base: CPython $("$py" -c 'import platform; print(platform.python_version())') from $prefix -> /usr/local"
mkdir -p "$root/usr/local/bin" "$root/usr/local/lib"
cp -a "$prefix"/bin/python3.12 "$root/usr/local/bin/"
cp -a "$prefix"/lib/libpython3.12*.so* "$root/usr/local/lib/" 2>/dev/null || true
tar -C "$prefix/lib" -c --exclude=python3.12/site-packages --exclude=python3.12/test \
  --exclude=python3.12/idlelib --exclude=python3.12/tkinter --exclude=python3.12/turtledemo \
  --exclude='python3.12/config-3.12*' --exclude='*_tkinter*' --exclude=__pycache__ python3.12 \
  | tar -C "$root/usr/local/lib" -x
mkdir -p "$root/usr/local/lib/python3.12/site-packages"
# The host's CA bundle: a TLS-inspecting proxy's CA, if the host trusts one, so that pip
# (told so by /etc/pip.conf) and apt work inside the build as they do on the host.
cp /etc/ssl/certs/ca-certificates.crt "$root/usr/local/share/ca-certificates/host-bundle.crt"
chroot "$root" update-ca-certificates >/dev/null
printf '[global]\ncert = /etc/ssl/certs/ca-certificates.crt\n' >"$root/etc/pip.conf"
chroot "$root" ldconfig
ln -sf python3.12 "$root/usr/local/bin/python3"
ln -sf python3.12 "$root/usr/local/bin/python"
chroot "$root" /usr/local/bin/python3.12 -m ensurepip --default-pip >/dev/null 2>&1
chroot "$root" /usr/local/bin/python -c 'import ssl, sqlite3, ctypes, zlib, lzma, bz2, uuid'
rm -rf "$root"/var/cache/apt/archives/*.deb "$root"/var/lib/apt/lists/*

tar -C "$root" -c . | "$ENGINE" import \
  --change 'ENV PATH=/usr/local/bin:/usr/local/sbin:/usr/sbin:/usr/bin:/sbin:/bin' \
  --change 'ENV LANG=C.UTF-8' --change 'CMD ["python3"]' - "$IMAGE" >/dev/null
echo "make_base: $IMAGE ($("$ENGINE" image inspect --format '{{.Size}}' "$IMAGE" | numfmt --to=iec))"
