#!/usr/bin/env bash
# Real low-poly characters from 0 A.D. (Debian's 0ad-data; art CC-BY-SA 3.0, Wildfire
# Games), skinned to one biped skeleton and posed by frames of the game's animation clips:
#   OUT/biped        30 test triplets with exact truth: the 12 characters of
#                    scripts/zero-ad-test-characters.txt (10 with a head prop, 447-546
#                    vertices once welded) in frames of the 247 infantry clips. Score with
#                    build/bin/posetransfer-eval --triplets OUT/biped [--model M]
#   OUT/train-root   training identities for posetransfer-train --extra_data: the other 23
#                    bodies (scripts/zero-ad-train-characters.txt), 24 frames each of the
#                    395 other clips (citizens, gatherers, fishers, riders, formations)
#   scripts/zero-ad-data.sh [OUT]       (default out/zero-ad)
# Downloads the 1.4 GB package once (apt-get download: no install), keeps only the files
# used (about 60 MB, OUT/files) and needs about 5 GB free while it unpacks.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/out/zero-ad}
files=$out/files
public=usr/share/games/0ad/mods/public/public.zip

"$root/scripts/install-deps.sh"
if ! command -v unzip >/dev/null 2>&1; then
  echo "zero-ad-data: installing unzip"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends unzip >/dev/null
fi
if [[ ! -f "$files/.complete" ]]; then
  mkdir -p "$out"
  tmp=$(mktemp -d "$out/download.XXXXXX")
  trap 'rm -rf "$tmp"' EXIT
  echo "zero-ad-data: downloading 0ad-data (1.4 GB)"
  (cd "$tmp" && apt-get download 0ad-data 2>&1 | grep -v "^W: Download is performed unsandboxed" || true)
  deb=$(ls "$tmp"/0ad-data_*_all.deb)
  dpkg-deb --fsys-tarfile "$deb" | tar -x -C "$tmp" "./$public" ./usr/share/doc/0ad-data/copyright
  rm "$deb"
  rm -rf "$files" && mkdir -p "$files"
  unzip -q -o "$tmp/$public" 'art/meshes/skeletal/new/*' 'art/meshes/props/*head*' \
    'art/animation/biped/*' -d "$files"
  cp "$tmp/usr/share/doc/0ad-data/copyright" "$files/COPYRIGHT.0ad-data"
  touch "$files/.complete"
fi
cp "$root/scripts/zero-ad-test-characters.txt" "$root/scripts/zero-ad-train-characters.txt" "$files/"
"$root/scripts/build.sh" posetransfer-zeroad >/dev/null
clips=$files/art/animation/biped
other_clips=$(find "$clips" -mindepth 1 -maxdepth 1 -type d ! -name infantry | sort | paste -sd,)
"$root/build/bin/posetransfer-zeroad" triplets --characters "$files/zero-ad-test-characters.txt" \
  --animations "$clips/infantry" --out "$out/biped" --count 30 --seed 1
"$root/build/bin/posetransfer-zeroad" train --characters "$files/zero-ad-train-characters.txt" \
  --animations "$other_clips" --out "$out/train-root" --poses 24 --seed 2
cp "$files/COPYRIGHT.0ad-data" "$out/biped/"
cp "$files/COPYRIGHT.0ad-data" "$out/train-root/"
