#!/usr/bin/env bash
# Builds a second set of real-character triplets, from 0 A.D.'s low-poly biped characters
# (Debian's 0ad-data, art under CC-BY-SA 3.0 by Wildfire Games): the characters of
# scripts/zero-ad-characters.txt (14 bodies, 12 with a head prop, 447-546 vertices once
# welded) posed by frames of the game's 642 biped animation clips, 30 triplets with exact
# truth (they share one skeleton). Score them with
#   build/bin/posetransfer-eval --triplets out/zero-ad/biped [--model models/humanoid/N]
#   scripts/zero-ad-triplets.sh [OUT_DIR]       (default out/zero-ad/biped)
# Downloads the 1.4 GB package once (apt-get download: no install), keeps only the files
# used (about 60 MB, out/zero-ad/files) and needs about 5 GB free while it unpacks.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/out/zero-ad/biped}
files=$root/out/zero-ad/files
public=usr/share/games/0ad/mods/public/public.zip

"$root/scripts/install-deps.sh"
if ! command -v unzip >/dev/null 2>&1; then
  echo "zero-ad-triplets: installing unzip"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends unzip >/dev/null
fi
if [[ ! -f "$files/.complete" ]]; then
  tmp=$(mktemp -d "$root/out/zero-ad-download.XXXXXX")
  trap 'rm -rf "$tmp"' EXIT
  echo "zero-ad-triplets: downloading 0ad-data (1.4 GB)"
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
cp "$root/scripts/zero-ad-characters.txt" "$files/characters.txt"
"$root/scripts/build.sh" posetransfer-triplets >/dev/null
"$root/build/bin/posetransfer-triplets" --characters "$files/characters.txt" \
  --animations "$files/art/animation/biped" --out "$out" --count 30 --seed 1
cp "$files/COPYRIGHT.0ad-data" "$out/"
