#!/usr/bin/env bash
# Rendered-mode smoke test: build the `view` binary, run it under Xvfb with Mesa's software
# Vulkan driver (no GPU needed), write a screenshot (and one with `--drive`), and fail when the run does not exit by
# itself, when the picture is missing, blank or one colour, or when the rendered W differs from
# the headless W (the example checks that itself and exits 3).
#   bash scripts/render-smoke.sh [OUT.png]
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-out/render-smoke.png}"
mkdir -p "$(dirname "$out")"
pkgs="xvfb xauth mesa-vulkan-drivers libvulkan1 libxkbcommon-x11-0 libx11-xcb1 libxcursor1 libxrandr2 libxi6"
missing=""
for p in $pkgs; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
if [ -n "$missing" ]; then
  if [ "$(id -u)" = 0 ]; then
    echo "== installing$missing"
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $missing >/dev/null
  else
    echo "render-smoke: missing packages:$missing (apt-get install them)" >&2; exit 1
  fi
fi
# The render feature set builds bevy again; keep it in a target folder of its own.
export CARGO_TARGET_DIR="${RENDER_TARGET_DIR:-$HOME/.cache/honker-render}"
echo "== building the viewer"
cargo build --release --features render --bin view
bin="$CARGO_TARGET_DIR/release/view"
rm -f "$out"
echo "== without a display: one line and exit 2, not winit's panic"
set +e
nodisp=$(env -u DISPLAY -u WAYLAND_DISPLAY -u WAYLAND_SOCKET "$bin" --frames 1 2>&1)
code=$?
set -e
if [ "$code" != 2 ] || [ "$(printf '%s\n' "$nodisp" | wc -l)" != 1 ] || ! printf '%s' "$nodisp" | grep -q "no display"; then
  echo "render-smoke: without a display the viewer gave exit $code and: $nodisp" >&2; exit 1
fi
echo "== running under Xvfb"
timeout 600 xvfb-run -a -s "-screen 0 1280x720x24" "$bin" \
  --scenario assets/scenarios/offroad-1.toml --screenshot "$out" --frames 90
[ -s "$out" ] || { echo "render-smoke: no screenshot at $out" >&2; exit 1; }
python3 - "$out" <<'PY'
import struct, sys, zlib
data = open(sys.argv[1], 'rb').read()
assert data[:8] == b'\x89PNG\r\n\x1a\n', 'not a PNG'
pos, idat, w = 8, b'', 0
while pos < len(data):
    n, kind = struct.unpack('>I4s', data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + n]
    if kind == b'IHDR':
        w, h, depth, ctype = struct.unpack('>IIBB', body[:10])
        bpp = {2: 3, 6: 4}[ctype]
    elif kind == b'IDAT':
        idat += body
    pos += 12 + n
raw = zlib.decompress(idat)
stride = w * bpp
prev = bytearray(stride)
colours = set()
for y in range(h):
    f = raw[y * (stride + 1)]
    line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
    for i in range(stride):
        a = line[i - bpp] if i >= bpp else 0
        b = prev[i]
        c = prev[i - bpp] if i >= bpp else 0
        if f == 1: line[i] = (line[i] + a) & 255
        elif f == 2: line[i] = (line[i] + b) & 255
        elif f == 3: line[i] = (line[i] + (a + b) // 2) & 255
        elif f == 4:
            p = a + b - c; pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    if y % 8 == 0:
        for x in range(0, w, 8):
            colours.add(bytes(line[x * bpp:x * bpp + 3]))
    prev = line
print(f'render-smoke: {w}x{h}, {len(colours)} distinct sampled colours')
sys.exit(0 if len(colours) > 50 else 1)
PY
echo "== driving (--drive) under Xvfb: tyres that grip and steer, the same W headless"
drive_out="${out%.png}-drive.png"
rm -f "$drive_out"
timeout 600 xvfb-run -a -s "-screen 0 1280x720x24" "$bin" \
  --drive --scenario assets/scenarios/class-c-60kmh.toml --screenshot "$drive_out" --frames 60
[ -s "$drive_out" ] || { echo "render-smoke: no screenshot at $drive_out" >&2; exit 1; }
echo "render-smoke: ok ($out, $drive_out)"
