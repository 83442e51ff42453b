#!/usr/bin/env bash
# Writes the fuzz targets' seed corpora into tests/fixtures/fuzz/<target>/ from scenes twintex
# makes itself (synth, convert, texture) and a few hand-written files. Run from the repository
# root with a built twintex:   tests/fuzz/make_seeds.sh [build/bin/twintex]
set -euo pipefail
cd "$(dirname "$0")/../.."
T=${1:-build/bin/twintex}
OUT=tests/fixtures/fuzz
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
rm -rf "$OUT"
mkdir -p "$OUT"/{ply,obj,colmap_text,colmap_binary,cam,strecha,config,glb,image}
"$T" -q synth --preset box --image-size 32x24 --views 2 --out "$TMP/box"
"$T" -q convert "$TMP/box" --to colmap-bin --out "$TMP/bin"
"$T" -q texture "$TMP/box" --out "$TMP/tex"
sep=$'\n--8<--\n'
cp "$TMP/box/proxy.ply" "$OUT/ply/box_ascii.ply"
python3 - "$TMP/box/proxy.ply" "$OUT/ply" <<'PY'
import struct, sys
lines = open(sys.argv[1]).read().split("\n")
nv = int(next(l for l in lines if l.startswith("element vertex")).split()[2])
nf = int(next(l for l in lines if l.startswith("element face")).split()[2])
body = lines[lines.index("end_header") + 1:]
verts = [list(map(float, l.split()[:3])) for l in body[:nv]]
faces = [list(map(int, l.split()[1:])) for l in body[nv:nv + nf]]
for name, fmt, e in (("box_le.ply", "binary_little_endian", "<"), ("box_be.ply", "binary_big_endian", ">")):
    head = (f"ply\nformat {fmt} 1.0\nelement vertex {nv}\nproperty float x\nproperty float y\n"
            f"property float z\nelement face {nf}\nproperty list uchar int vertex_indices\nend_header\n")
    data = head.encode() + b"".join(struct.pack(e + "3f", *v) for v in verts)
    data += b"".join(struct.pack(e + "B", len(f)) + struct.pack(e + f"{len(f)}i", *f) for f in faces)
    open(f"{sys.argv[2]}/{name}", "wb").write(data)
PY
cat > "$OUT/obj/quads.obj" <<'OBJ'
# two quads, UVs, groups and a material
mtllib quads.mtl
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 1 0 1
v 0 0 1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
g wall
usemtl a
f 1/1 2/2 3/3 4/4
g ground
f -6/1 -5/2 -2/3 -1/4
OBJ
cp "$TMP/tex/model.obj" "$OUT/obj/textured.obj"
# COLMAP text: the two-view box, points cut to the first 30.
{ cat "$TMP/box/sparse/cameras.txt"; printf '%s' "$sep"; cat "$TMP/box/sparse/images.txt";
  printf '%s' "$sep"; head -n 33 "$TMP/box/sparse/points3D.txt"; } > "$OUT/colmap_text/box.txt"
{ cat "$TMP/bin/cameras.bin"; printf '%s' "$sep"; cat "$TMP/bin/images.bin"; printf '%s' "$sep";
  cat "$TMP/bin/points3D.bin"; } > "$OUT/colmap_binary/box.bin"
cp "$TMP/box/cams/0000.cam" "$OUT/cam/box.cam"
printf '0.5 0 0 0 1 0 0 0 1 0 0 1\n1.2 -0.1 0.02 1.01 0.49 0.51\n' > "$OUT/cam/distorted.cam"
cat > "$OUT/strecha/view.camera" <<'CAM'
2759.48 0 1520.69
0 2764.16 1006.81
0 0 1
0 0 0
0 0 1
1 0 0
0 1 0
-7.67 -2.81 0.12
3072 2048
CAM
sed -n '/^```yaml$/,/^```$/p' docs/config.md | sed '1d;$d' > "$OUT/config/defaults.yaml"
printf 'stitch:\n  enabled: false\nviews:\n  texel_size: 0.01\n' > "$OUT/config/small.yaml"
cp "$TMP/tex/model.glb" "$OUT/glb/box.glb"
cp "$TMP/box/images/0000.jpg" "$OUT/image/photo.jpg"
cp "$TMP/tex/model_atlas_0.png" "$OUT/image/atlas.png"
echo "seeds in $OUT: $(find "$OUT" -type f | wc -l) files, $(du -sh "$OUT" | cut -f1)"
