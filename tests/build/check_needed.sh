#!/usr/bin/env bash
# Build.PpsimLinksHdf5Statically: an executable linked with HDF5's static library (CMakeLists.txt,
# PPSIM_STATIC_HDF5) needs neither libhdf5 nor what only the shared libhdf5 brings (libcurl, libcrypto), nor
# MPI's C++ bindings (libmpi_cxx): each of those is loaded and relocated at every start. And the executables given
# before `--ceres` need nothing of Ceres Solver's chain (libceres, or what Debian's static libceres.a brings: glog,
# gflags, SuiteSparse, LAPACK, BLAS): only ppsim-calibrate, given after it, links Ceres (app/CMakeLists.txt).
# Prints the list it checks.
# Usage: check_needed.sh STATIC(ON|OFF) EXECUTABLE... [--ceres EXECUTABLE...]
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: check_needed.sh STATIC EXECUTABLE... [--ceres EXECUTABLE...]" >&2; exit 2; }
static=$1
shift
status=0
ceres_allowed=0
for exe in "$@"; do
  if [ "$exe" = --ceres ]; then
    ceres_allowed=1
    continue
  fi
  needed=$(readelf -d "$exe" | sed -n 's/.*(NEEDED).*\[\(.*\)\]$/\1/p' | tr '\n' ' ')
  echo "$exe: NEEDED $needed"
  [ -n "$needed" ] || { echo "$exe: no NEEDED entries: not a dynamic executable?" >&2; status=1; }
  forbidden=(libmpi_cxx)
  [ "$static" = ON ] && forbidden+=(libhdf5 libcurl libcrypto)
  [ "$ceres_allowed" = 1 ] || forbidden+=(libceres libglog libgflags libcholmod libcxsparse libspqr liblapack libf77blas libblas libatlas libopenblas)
  for lib in "${forbidden[@]}"; do
    case " $needed" in
      *" $lib"*) echo "$exe: needs $lib" >&2; status=1 ;;
    esac
  done
done
exit $status
