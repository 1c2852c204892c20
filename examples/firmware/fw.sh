#!/bin/sh
# examples/firmware/fw.sh - make firmware / make firmware-check.
#
# Usage: fw.sh build|check|run OUT INVANIM CC ARM_CC ARM_SIZE QEMU_ARM LIB
#
#   data   (both modes, once): the built-in demo motions (INVANIM motions),
#          rendered textured with noise at 160x120 (the demo's camera with
#          f, cx, cy halved), a flow model learned from the training takes
#          (region 40,0,80,120, grid 10x12), and OUT/fw_data.c from the
#          sequence clip's first 180 frames (raise, wave, squat; mkdata: frames cropped to the region, the model
#          the model as a flash image of the parsed struct, the grammars as text).
#   build  the bare-metal Cortex-M4 ELF (startup.c, fw.ld, -nostdlib: of
#          newlib only memcpy, memset, memmove, memcmp, strlen; libgcc), arm-none-eabi-size, and the
#          pipeline's own flash and RAM apart from the frames.
#   check  the same pipeline on the host, on 32-bit ARM (newlib rdimon
#          semihosting, cortex-a9) under qemu-arm, and on the host with the
#          fast (non-lean) watcher: the outputs must be equal byte for byte
#          (the last without its memory line).
#   run    the bare-metal firmware (-Os) on QEMU's mps2-an386 Cortex-M4
#          board (qemu-system-arm, semihosting for its lines, -icount): its
#          output equal to the host's byte for byte (the memory line apart),
#          its stack's high-water mark within fw.ld's, and the instructions
#          per frame of the lean pipeline.
# Missing arm-none-eabi-gcc (or qemu-arm for check, qemu-system-arm for
# run): "skipped: ..." and exit 0.
mode=$1; OUT=$2; INVANIM=$3; CC=${4:-cc}; ARM_CC=${5:-arm-none-eabi-gcc}; ARM_SIZE=${6:-arm-none-eabi-size}
QEMU_ARM=${7:-qemu-arm}; LIB=$8
S=examples/firmware
have() { command -v "$1" >/dev/null 2>&1; }
if ! have "$ARM_CC" || ! have "$ARM_SIZE"; then
  echo "firmware: skipped: $ARM_CC not found (Debian: apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi)"
  exit 0
fi
mkdir -p "$OUT" || exit 1
WARN="-std=c99 -Wall -Wextra -Wpedantic -Werror"
CFG="-DINVANIM_CONFIG_FILE=\"examples/firmware/fw_config.h\""
SRC="$S/board.c $S/fw_pipeline.c $S/fw_main.c invanim.c $OUT/fw_data.c"
INC="-I. -I$S"

# ---- data ---------------------------------------------------------------
D="$OUT/data"
# made again when anything the image's layout or contents come from changed
# (the model struct is written as bytes: a field added to invanim.h moves it)
if [ ! -s "$OUT/fw_data.c" ] || [ "$S/mkdata.c" -nt "$OUT/fw_data.c" ] ||
   [ "$S/alert.pcfg" -nt "$OUT/fw_data.c" ] || [ "$S/routine.pcfg" -nt "$OUT/fw_data.c" ] ||
   [ invanim.h -nt "$OUT/fw_data.c" ] || [ invanim.c -nt "$OUT/fw_data.c" ] ||
   [ "$S/fw_config.h" -nt "$OUT/fw_data.c" ] || [ "$INVANIM" -nt "$OUT/fw_data.c" ]; then
  CAM=150,80,60,160,120:0,100,340:0,95,0
  rm -rf "$D" && mkdir -p "$D" || exit 1
  "$INVANIM" motions "$D" >/dev/null || { echo "firmware: '$INVANIM motions' failed"; exit 1; }
  for f in "$D"/train_*.bvh "$D"/sequence.bvh; do
    "$INVANIM" render "$f" --camera "$CAM" --textured --noise 2 -o "${f%.bvh}.y4m" || exit 1
  done
  set --
  for f in "$D"/train_*.y4m; do
    l=$(basename "$f" .y4m | sed 's/^train_\(.*\)_[0-9]*$/\1/')
    set -- "$@" "$f:$l"
  done
  "$INVANIM" learn -o "$D/actions.model" --roi 40,0,80,120 --grid 10x12 "$@" >/dev/null || exit 1
  # mkdata with the firmware's capacities (it parses the model as the firmware would)
  $CC $WARN -O2 $CFG -I. -Iport -o "$OUT/mkdata" "$S/mkdata.c" invanim.c port/ia_y4m.c port/ia_file.c port/ia_port.c port/ia_os.c -lm || exit 1
  "$OUT/mkdata" -o "$OUT/fw_data.c" --model "$D/actions.model" \
    --grammar "alert=$S/alert.pcfg" --grammar "routine=$S/routine.pcfg" --frames 180 "$D/sequence.y4m" || exit 1
fi

if [ "$mode" = build ]; then
  M4="-mcpu=cortex-m4 -mthumb -mfloat-abi=soft -Os -ffunction-sections -fdata-sections"
  $ARM_CC $WARN $M4 -DFW_BARE_METAL $CFG $INC -nostartfiles -nostdlib -T "$S/fw.ld" \
    -Wl,--gc-sections -Wl,-Map,"$OUT/fw.map" -o "$OUT/fw.elf" "$S/startup.c" $SRC -lc -lgcc || exit 1
  echo "== firmware: $OUT/fw.elf (Cortex-M4, -Os, --gc-sections, no C library but memcpy, memset, memmove, memcmp, strlen and libgcc)"
  $ARM_SIZE "$OUT/fw.elf"
  $ARM_SIZE -A "$OUT/fw.elf" | awk '
    $1 == ".isr_vector" || $1 == ".text" || $1 == ".ARM.exidx" { code += $2 }
    $1 == ".data" { data = $2 }  $1 == ".bss" { bss = $2 }  $1 == ".stack" { stack = $2 }
    $1 == ".frames" { frames = $2 }
    END {
      printf "firmware: pipeline flash %d bytes (%.1f KB: code and constants %d, .data %d), RAM %d bytes (%.1f KB: .data %d, .bss %d, stack %d)\n",
        code + data, (code + data) / 1024, code, data, data + bss + stack, (data + bss + stack) / 1024, data, bss, stack
      printf "firmware: frame data %d bytes of flash (%.1f KB); with it flash %d bytes (%.1f KB)\n",
        frames, frames / 1024, code + data + frames, (code + data + frames) / 1024
      if (code + data > 65536 || data + bss + stack > 65536) print "firmware: over the 64 KB target"
    }'
  exit 0
fi

# ---- check and run ----------------------------------------------------------
$CC $WARN -O2 $CFG $INC -o "$OUT/fw_host" $SRC || exit 1
"$OUT/fw_host" > "$OUT/fw_host.out" || { echo "firmware: the host run failed"; tail -3 "$OUT/fw_host.out"; exit 1; }

if [ "$mode" = run ]; then
  # The bare-metal firmware (-Os, as make firmware builds it) on QEMU's
  # mps2-an386 (a Cortex-M4 board): fw_mps2.ld, the alarm on the board's
  # FPGA LED, the lines through semihosting; -icount: one instruction, one
  # step of the virtual clock that SysTick counts.
  QEMU_SYS=${QEMU_SYSTEM_ARM:-qemu-system-arm}
  if ! have "$QEMU_SYS"; then
    echo "firmware-run: skipped: $QEMU_SYS not found (Debian: apt-get install qemu-system-arm)"
    exit 0
  fi
  M4="-mcpu=cortex-m4 -mthumb -mfloat-abi=soft -Os -ffunction-sections -fdata-sections"
  $ARM_CC $WARN $M4 -DFW_BARE_METAL -DFW_MPS2 $CFG $INC -nostartfiles -nostdlib -T "$S/fw_mps2.ld" \
    -Wl,--gc-sections -o "$OUT/fw_mps2.elf" "$S/startup.c" $SRC -lc -lgcc || exit 1
  if have timeout; then TO="timeout 600"; else TO=; fi
  $TO "$QEMU_SYS" -M mps2-an386 -cpu cortex-m4 -nographic -monitor none -serial none \
    -semihosting-config enable=on,target=native -icount shift=0 -kernel "$OUT/fw_mps2.elf" \
    > "$OUT/fw_mps2.stdout" 2> "$OUT/fw_mps2.raw"
  rc=$?
  # semihosting writes to QEMU's stderr; QEMU's own notes start with its name
  grep -v "^$(basename "$QEMU_SYS"):" "$OUT/fw_mps2.raw" > "$OUT/fw_mps2.out"
  status=0
  [ "$rc" -eq 0 ] || { echo "firmware-run: FAIL: QEMU exit $rc"; tail -n 5 "$OUT/fw_mps2.raw"; status=1; }
  grep -v '^icount' "$OUT/fw_mps2.out" | grep -v '^memory' > "$OUT/fw_mps2.cmp"
  grep -v '^memory' "$OUT/fw_host.out" > "$OUT/fw_host.cmp"
  if cmp -s "$OUT/fw_host.cmp" "$OUT/fw_mps2.cmp"; then
    echo "firmware-run: the Cortex-M4 firmware on QEMU mps2-an386 and the host: equal byte for byte: $(wc -l < "$OUT/fw_host.cmp") lines, $(wc -c < "$OUT/fw_host.cmp") bytes (memory lines apart: host $(sed -n 's/^memory //p' "$OUT/fw_host.out"), board $(sed -n 's/^memory //p' "$OUT/fw_mps2.out"))"
  else
    echo "firmware-run: FAIL: the board's output differs from the host's (diff $OUT/fw_host.cmp $OUT/fw_mps2.cmp)"
    status=1
  fi
  grep -E '^(action|alarm|gpio|end)' "$OUT/fw_mps2.out" | sed 's/^/   /'
  stack=$(sed -n 's/^icount stack_used //p' "$OUT/fw_mps2.out")
  budget=$(sed -n 's/^FW_STACK = \([0-9]*\)K;.*/\1/p' "$S/fw.ld")
  budget=$((${budget:-0} * 1024))
  if [ -n "$stack" ] && [ "$stack" -le "$budget" ]; then
    echo "firmware-run: stack used $stack bytes of the $budget fw.ld gives"
  else
    echo "firmware-run: FAIL: stack used ${stack:-?} bytes, fw.ld gives $budget"; status=1
  fi
  awk '$1 == "icount" && $2 == "calibration_insns" { ipt = $3 / $5 }
       $1 == "icount" && $2 == "watch_frame" { frames = $4 }
       $1 == "icount" && ($2 == "watch_frame" || $2 == "pipeline") {
         n = frames; mean = $6 * ipt / n; max = $8 * ipt  # (the pipeline: the final flush with the last frame)
         printf "firmware-run: %s: %d frames, %.2f M instructions a frame (max %.2f M); at 168 MHz, one instruction a cycle: %.1f ms (max %.1f ms), %.1f frames/s\n",
           $2 == "pipeline" ? "lean pipeline (watcher, recogniser, parsers, alarm)" : "ia_watch_frame (lean LK, descriptors, recognition)",
           n, mean / 1e6, max / 1e6, mean / 168e3, max / 168e3, 168e6 / mean }
       END { if (!ipt) print "firmware-run: FAIL: no instruction counts" }' "$OUT/fw_mps2.out"
  grep -q '^icount pipeline' "$OUT/fw_mps2.out" || status=1
  exit $status
fi
status=0
# the fast watcher on the host: the same lines but the work area's size
$CC $WARN -O2 $CFG -DINVANIM_WATCH_LEAN=0 -DFW_WATCH_WORK=600000 $INC -o "$OUT/fw_host_fast" $SRC || exit 1
"$OUT/fw_host_fast" > "$OUT/fw_host_fast.out" || { echo "firmware: the host run (fast path) failed"; exit 1; }
if grep -v '^memory' "$OUT/fw_host.out" | cmp -s - "$(grep -v '^memory' "$OUT/fw_host_fast.out" > "$OUT/fw_fast.cmp"; echo "$OUT/fw_fast.cmp")"; then
  echo "firmware: lean and fast watchers on the host: equal ($(grep -c '^f ' "$OUT/fw_host.out") frames)"
else
  echo "firmware: FAIL: the lean and fast watchers differ (diff $OUT/fw_host.out $OUT/fw_host_fast.out)"; status=1
fi
if ! have "$QEMU_ARM"; then
  echo "firmware-check: skipped: $QEMU_ARM not found (Debian: apt-get install qemu-user)"
  exit $status
fi
$ARM_CC --specs=rdimon.specs -mcpu=cortex-a9 -O2 $WARN $CFG $INC -o "$OUT/fw_qemu.elf" $SRC || exit 1
"$QEMU_ARM" -cpu cortex-a9 "$OUT/fw_qemu.elf" > "$OUT/fw_qemu.out" || { echo "firmware: the qemu-arm run failed"; status=1; }
# the memory line gives sizes of structs holding pointers: left out
grep -v '^memory' "$OUT/fw_host.out" > "$OUT/fw_host.cmp"
grep -v '^memory' "$OUT/fw_qemu.out" > "$OUT/fw_qemu.cmp"
if cmp -s "$OUT/fw_host.cmp" "$OUT/fw_qemu.cmp"; then
  echo "firmware: host and 32-bit ARM (qemu-arm) outputs equal byte for byte: $(wc -l < "$OUT/fw_host.cmp") lines, $(wc -c < "$OUT/fw_host.cmp") bytes (the memory lines apart: host $(sed -n 's/^memory //p' "$OUT/fw_host.out"), arm $(sed -n 's/^memory //p' "$OUT/fw_qemu.out"))"
else
  echo "firmware: FAIL: host and qemu-arm outputs differ (diff $OUT/fw_host.out $OUT/fw_qemu.out)"; status=1
fi
grep -E '^(action|post|alarm|gpio|end)' "$OUT/fw_host.out" | sed 's/^/   /'
exit $status
