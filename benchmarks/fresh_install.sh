#!/usr/bin/env bash
# Benchmark: the README's two commands on a fresh clone with empty package caches.
#
#   benchmarks/fresh_install.sh [COMMIT] [WORKDIR]      (default: HEAD, a new temporary folder)
#
# Clones this repository at COMMIT three times and, with empty pip and uv caches and no pip
# configuration (as on a bare machine), times: `scripts/setup-venv` alone (the runtime install
# that ./run-demo starts with), the whole `./run-demo`, and the whole `.ci/run`. Prints one
# line per step: wall seconds and exit status. Needs PyPI; takes about 10 minutes.
set -uo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
commit=${1:-HEAD}
work=${2:-$(mktemp -d "${TMPDIR:-/tmp}/aheadcover-fresh.XXXXXX")}
export PIP_CONFIG_FILE=/dev/null
step() {  # step NAME DIR COMMAND...
    local name=$1 dir=$2; shift 2
    rm -rf "$work/cache"
    export PIP_CACHE_DIR=$work/cache/pip UV_CACHE_DIR=$work/cache/uv
    local t0 t1 rc
    t0=$(date +%s.%N)
    (cd "$dir" && "$@" > "$work/$name.log" 2>&1)
    rc=$?
    t1=$(date +%s.%N)
    printf '%-22s %7.1f s  exit %d  (log: %s)\n' "$name" "$(echo "$t1 - $t0" | bc)" "$rc" \
        "$work/$name.log"
}
for job in install demo ci; do
    git clone -q "$repo" "$work/$job" && git -C "$work/$job" checkout -q "$commit"
done
echo "fresh clones of $(git -C "$repo" rev-parse --short "$commit") in $work"
step setup-venv "$work/install" scripts/setup-venv
step run-demo "$work/demo" ./run-demo
step ci-run "$work/ci" .ci/run
