#!/bin/sh
# cvode_build.sh PREFIX: builds SUNDIALS CVODE (static, -O2) from the Debian
# source package into PREFIX, for the benchmark only (the program never links it).
# Why rebuild: Debian's libsundials 6.4.1 is configured with CMAKE_C_FLAGS=-fcommon,
# which drops the -O2 of dpkg's CFLAGS, so it runs unoptimised; timing a peer
# built at -O0 against our -O2 code would be unfair.
# Needs network; as root it adds a deb-src line for bookworm if apt has none.
set -eu
prefix=$(mkdir -p "$1" && cd "$1" && pwd)
if [ -f "$prefix/lib/libsundials_cvode.a" ]; then echo "cvode: already built in $prefix"; exit 0; fi
work="$prefix/src"
mkdir -p "$work"
cd "$work"
if ! ls sundials_*.orig.tar.* >/dev/null 2>&1; then
  if ! grep -rqs '^deb-src\|^Types:.*deb-src' /etc/apt/sources.list /etc/apt/sources.list.d/; then
    if [ "$(id -u)" != 0 ]; then
      echo "cvode: apt has no deb-src line; run make bench as root, or add one:" >&2
      echo "  deb-src http://deb.debian.org/debian bookworm main" >&2
      exit 1
    fi
    echo "cvode: adding /etc/apt/sources.list.d/deb-src.list (bookworm source packages)"
    cat > /etc/apt/sources.list.d/deb-src.list <<SRC
deb-src http://deb.debian.org/debian bookworm main
deb-src http://deb.debian.org/debian bookworm-updates main
deb-src http://deb.debian.org/debian-security bookworm-security main
SRC
    apt-get update -q
  elif ! apt-cache showsrc sundials >/dev/null 2>&1 || [ -z "$(apt-cache showsrc sundials 2>/dev/null)" ]; then
    apt-get update -q
  fi
  # download only: unpacking with dpkg-source would need dpkg-dev; the orig
  # tarball is all we build from (Debian's patches touch only install paths)
  apt-get source -q --download-only sundials
fi
rm -rf sundials-src && mkdir sundials-src
tar xf sundials_*.orig.tar.* -C sundials-src --strip-components=1
command -v cmake >/dev/null || { echo "cvode: cmake is needed: apt-get install -y cmake" >&2; exit 1; }
cmake -S sundials-src -B build -DCMAKE_INSTALL_PREFIX="$prefix" -DCMAKE_INSTALL_LIBDIR=lib \
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_C_FLAGS_RELEASE="-O2 -DNDEBUG" \
  -DBUILD_SHARED_LIBS=OFF -DBUILD_STATIC_LIBS=ON \
  -DBUILD_ARKODE=OFF -DBUILD_CVODE=ON -DBUILD_CVODES=OFF -DBUILD_IDA=OFF -DBUILD_IDAS=OFF -DBUILD_KINSOL=OFF \
  -DBUILD_FORTRAN_MODULE_INTERFACE=OFF -DEXAMPLES_ENABLE_C=OFF -DEXAMPLES_ENABLE_CXX=OFF -DEXAMPLES_INSTALL=OFF \
  -DENABLE_MPI=OFF -DENABLE_OPENMP=OFF -DENABLE_PTHREAD=OFF -DENABLE_LAPACK=OFF >cmake.log 2>&1 \
  || { tail -20 cmake.log >&2; exit 1; }
cmake --build build -j "$(nproc)" >build.log 2>&1 || { tail -20 build.log >&2; exit 1; }
cmake --install build >install.log 2>&1
echo "cvode: built $(ls "$prefix"/lib/libsundials_*.a | wc -l) static libraries at -O2 in $prefix"
