# Sourced by the bench scripts, from the repository root: the build, the CLI, the output folder
# (the script's first argument, else a new temporary one) and the header line of the run.
BUILD=${BUILD:-build}
T="$BUILD/bin/twintex"
OUT=${1:-$(mktemp -d)}
mkdir -p "$OUT"
echo "commit $(git rev-parse --short HEAD), $(date -u +%F), $(nproc) cores"
