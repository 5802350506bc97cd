#!/usr/bin/env bash
# Start-up: libtorch and Mesa are loaded only by the commands that need them (core/plugin.h,
# sim/render/gl_api.h). A command that runs no network works without the torch plugin; one that
# does names the plugin it could not load and exits 2.
set -uo pipefail
simip=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
source "$(dirname "$0")/check_lib.sh"

check "the program is not linked to libtorch" "! readelf -d '$simip' | grep -q torch"
check "the program is not linked to Mesa" "! readelf -d '$simip' | grep -qi osmesa"
LD_DEBUG=files "$simip" --version >"$work/version" 2>"$work/ld"
check "--version runs" "grep -q '^simip ' '$work/version'"
check "--version maps neither libtorch, Mesa nor imgcodecs" "! grep -qiE 'libtorch|libOSMesa|imgcodecs' '$work/ld'"

export SIMIP_TORCH_PLUGIN="$work/no_such_plugin.so"
"$simip" render "$src/scenes/design_example.json" --out "$work/render" --quiet
check "render runs without the torch plugin" "[ $? -eq 0 ] && [ -f '$work/render/top/rgb.png' ]"
"$simip" check "$src/scenes/one_object.json" --out "$work/check" --no-timing --method simip \
  >/dev/null 2>&1
check "check (oracle) runs without the torch plugin" "[ $? -eq 0 ]"
"$simip" run "$src/scenes/one_object.json" --perception learned --out "$work/run" --quiet \
  2>"$work/err" >/dev/null
check "learned perception without the plugin exits 2" "[ $? -eq 2 ]"
check "and names the plugin" "grep -q '^error: .*no_such_plugin.so: ' '$work/err'"
echo "not a plugin" > "$work/bad_plugin.so"
SIMIP_TORCH_PLUGIN="$work/bad_plugin.so" "$simip" eval --data "$work/none" --out "$work/eval" \
  2>"$work/err" >/dev/null
check "a file that is not the plugin exits 2" "[ $? -eq 2 ]"
check "and says it cannot load it" "grep -q '^error: .*bad_plugin.so: cannot load' '$work/err'"
# PNGs are written by simip's own encoder: render needs no codecs plugin. Reading an image does.
SIMIP_CODECS_PLUGIN="$work/no_codecs.so" "$simip" render "$src/scenes/design_example.json" \
  --out "$work/render2" --quiet 2>"$work/err" >/dev/null
check "render writes its PNGs without the codecs plugin" \
  "[ $? -eq 0 ] && [ -f '$work/render2/top/rgb.png' ]"
SIMIP_CODECS_PLUGIN="$work/no_codecs.so" "$simip" plan --rgb "$work/render/top/rgb.png" \
  --out "$work/plan" --quiet 2>"$work/err" >/dev/null
check "reading an image without the codecs plugin: exit 2 naming the plugin" \
  "[ $? -eq 2 ] && grep -q '^error: .*no_codecs.so: ' '$work/err'"
check "and nothing half-written" "[ ! -e '$work/plan/plan.json' ]"
finish
