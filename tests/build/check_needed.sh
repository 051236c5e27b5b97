#!/usr/bin/env bash
# Build.PpsimLinksHdf5Statically: an executable linked with HDF5's static library (CMakeLists.txt,
# PPSIM_STATIC_HDF5) needs neither libhdf5 nor what only the shared libhdf5 brings (libcurl, libcrypto), nor
# MPI's C++ bindings (libmpi_cxx): each of those is loaded and relocated at every start. Prints the list it checks.
# Usage: check_needed.sh STATIC(ON|OFF) EXECUTABLE...
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: check_needed.sh STATIC EXECUTABLE..." >&2; exit 2; }
static=$1
shift
status=0
for exe in "$@"; do
  needed=$(readelf -d "$exe" | sed -n 's/.*(NEEDED).*\[\(.*\)\]$/\1/p' | tr '\n' ' ')
  echo "$exe: NEEDED $needed"
  [ -n "$needed" ] || { echo "$exe: no NEEDED entries: not a dynamic executable?" >&2; status=1; }
  forbidden=(libmpi_cxx)
  [ "$static" = ON ] && forbidden+=(libhdf5 libcurl libcrypto)
  for lib in "${forbidden[@]}"; do
    case " $needed" in
      *" $lib"*) echo "$exe: needs $lib" >&2; status=1 ;;
    esac
  done
done
exit $status
