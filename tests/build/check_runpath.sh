#!/usr/bin/env bash
# Build.RunpathHasNoEmptyEntry: the dynamic section of each executable given has no empty RUNPATH or RPATH entry
# (a leading, trailing or doubled ':'), which would make the loader search the current directory for every
# library it loads (CMakeLists.txt, CMAKE_BUILD_WITH_INSTALL_RPATH). Prints each path list it checks.
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: check_runpath.sh EXECUTABLE..." >&2; exit 2; }
status=0
for exe in "$@"; do
  paths=$(readelf -d "$exe" | sed -n 's/.*(R\(UN\)\{0,1\}PATH).*\[\(.*\)\]$/\2/p')
  if [ -z "$paths" ]; then
    echo "$exe: no RUNPATH"
    continue
  fi
  while IFS= read -r p; do
    echo "$exe: RUNPATH [$p]"
    case ":$p:" in
      *::*) echo "$exe: the RUNPATH has an empty entry: the loader would search the current directory" >&2; status=1 ;;
    esac
  done <<<"$paths"
done
exit $status
