#!/usr/bin/env bash
# Builds the Fast DDS peer (fastdds_peer.cpp) into OUT (default: target/fastdds_peer): the types
# from ros2_types.idl with fastddsgen, then g++ against the Debian Fast DDS packages
# (apt-get install fastdds-tools libfastrtps-dev fastddsgen). Rebuilds only when a source changed.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="${1:-$here/../../../target/fastdds_peer}"
mkdir -p "$out/generated"
binary="$out/fastdds_peer"
if [[ -x "$binary" && "$binary" -nt "$here/fastdds_peer.cpp" && "$binary" -nt "$here/ros2_types.idl" ]]; then
    exit 0
fi
for tool in fastddsgen g++; do
    command -v "$tool" >/dev/null || {
        echo "build.sh: $tool is missing: apt-get install fastdds-tools libfastrtps-dev fastddsgen g++" >&2
        exit 1
    }
done
fastddsgen -replace -d "$out/generated" "$here/ros2_types.idl" >/dev/null
g++ -std=c++17 -O1 -I"$out/generated" "$here/fastdds_peer.cpp" "$out/generated"/*.cxx \
    -lfastrtps -lfastcdr -o "$binary.tmp"
mv "$binary.tmp" "$binary"
