#!/bin/sh
# tests/fuzz.sh - `make fuzz`: libFuzzer (clang) under ASan + UBSan over every
# parser of untrusted input and every string the command line parses.
#
# Usage: tests/fuzz.sh BUILD_DIR [TARGET ...]
#   FUZZ_SECONDS  seconds per target (default 60)
#   FUZZ_PAR      targets run at once (default 1), each under nice -n 19
#   CLANG         the compiler (default clang)
#
# Targets (tests/fuzz_parsers.c, tests/fuzz_cli.c): bvh posevec shape pcfg
# prob prim pnm y4m wav model args lattice keyframes strokes points flowpts.
# Seed corpora are made here, at fuzz time, from ../shared/data (IA_DATA)
# when it is there and from the tool itself (models learned, clips
# rendered, lattices segmented by BUILD_DIR/invanim), under
# BUILD_DIR/fuzz/seeds; what libFuzzer finds goes to BUILD_DIR/fuzz/corpus.
# Nothing is copied into the source tree.  Per target: "fuzz: NAME: N runs
# in S s, ..." and exit 1 on any finding (its reproducer is named).
# Without clang's libFuzzer: "fuzz: skipped" and exit 0.
b=${1:-build}
shift
targets=${*:-"bvh posevec shape pcfg prob prim pnm y4m model args lattice keyframes strokes points flowpts previs wav"}
secs=${FUZZ_SECONDS:-60}
par=${FUZZ_PAR:-1}
cc=${CLANG:-clang}
data=${IA_DATA:-../shared/data}
inv="$b/invanim"
F="$b/fuzz"
SAN="-g -O1 -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined"

if ! command -v "$cc" >/dev/null 2>&1; then echo "fuzz: skipped (no $cc)"; exit 0; fi
mkdir -p "$F/obj" "$F/seeds" "$F/corpus" || exit 1
printf 'int LLVMFuzzerTestOneInput(const unsigned char *d, unsigned long n) { (void)d; (void)n; return 0; }\n' > "$F/probe.c"
if ! "$cc" -fsanitize=fuzzer "$F/probe.c" -o "$F/probe" 2>/dev/null; then
  echo "fuzz: skipped ($cc has no libFuzzer: Debian's libclang-rt-14-dev)"; exit 0
fi

# ---- objects (rebuilt when their source is newer) -----------------------------
objs_core=""
objs_cli=""
build_obj() { # SRC OBJ EXTRA...
  src=$1; obj=$2; shift 2
  if [ ! -f "$obj" ] || [ "$src" -nt "$obj" ] || [ invanim.h -nt "$obj" ] || [ examples/invanim/cli.h -nt "$obj" ]; then
    "$cc" $SAN -fsanitize=fuzzer-no-link -I. -Iport -Iexamples/invanim "$@" -c "$src" -o "$obj" || return 1
  fi
}
build_obj invanim.c "$F/obj/invanim.o" || exit 1
objs_core="$F/obj/invanim.o"
for p in port/*.c; do
  o="$F/obj/port_$(basename "$p" .c).o"
  build_obj "$p" "$o" || exit 1
  objs_core="$objs_core $o"
done
for c in examples/invanim/*.c; do
  n=$(basename "$c" .c)
  [ "$n" = main ] && continue
  build_obj "$c" "$F/obj/cli_$n.o" -D_POSIX_C_SOURCE=200809L || exit 1
  objs_cli="$objs_cli $F/obj/cli_$n.o"
done
without() { # NAME: the CLI objects but cli_NAME.o
  for o in $objs_cli; do case "$o" in */cli_$1.o) ;; *) printf '%s ' "$o" ;; esac; done
}
link_target() { # NAME
  t=$1
  case "$t" in
    bvh|posevec|shape|pcfg|prob|prim|pnm|y4m|wav|model|previs)
      "$cc" $SAN -fsanitize=fuzzer -I. -Iport -DFUZZ_FN="fuzz_$t" tests/fuzz_parsers.c $objs_core -lm -o "$F/$t" ;;
    args|lattice|keyframes)
      "$cc" $SAN -fsanitize=fuzzer -I. -Iport -Iexamples/invanim -DFUZZ_FN="fuzz_$t" tests/fuzz_cli.c $objs_cli \
        $objs_core -lm -o "$F/$t" ;;
    strokes|points|flowpts)
      case "$t" in strokes) file=learn; m=FUZZ_STROKES ;; points) file=fit; m=FUZZ_POINTS ;; *) file=flow; m=FUZZ_FLOWPTS ;; esac
      "$cc" $SAN -fsanitize=fuzzer -I. -Iport -Iexamples/invanim -D_POSIX_C_SOURCE=200809L -DFUZZ_FN="fuzz_$t" \
        -D$m "-DFUZZ_INCLUDE=\"$file.c\"" tests/fuzz_cli.c $(without "$file") $objs_core -lm -o "$F/$t" ;;
    *) echo "fuzz: unknown target $t"; return 1 ;;
  esac
}

# ---- seeds --------------------------------------------------------------------
seed() { # TARGET NAME: standard input into the seed corpus
  mkdir -p "$F/seeds/$1"
  cat > "$F/seeds/$1/$2"
}
make_seeds() {
  rm -rf "$F/seeds"
  mkdir -p "$F/seeds"
  s="$F/seeds/tmp"
  mkdir -p "$s"
  cp tests/arm.bvh "$s/arm.bvh"
  seed bvh arm < "$s/arm.bvh"
  seed posevec arm < "$s/arm.bvh"
  bvhs=""
  if [ -d "$data/mocap" ]; then
    bvhs=$(find "$data/mocap" -name '*.bvh' | sort | awk 'NR % 12 == 1' | head -n 12)
    for f in $bvhs; do
      head -c 24576 "$f" | seed bvh "$(basename "$f")"
      head -c 24576 "$f" | seed posevec "$(basename "$f")"
    done
  fi
  "$inv" motions "$s" --takes 2 >/dev/null 2>&1
  for f in "$s"/train_wave_1.bvh "$s"/other.bvh; do
    [ -f "$f" ] && head -c 24576 "$f" | seed posevec "m_$(basename "$f")"
  done
  printf 'b 0.2\nb_end 0.1\n# a comment\nb 0\n' | seed shape one
  for f in examples/previs/*.txt tests/previs/*.txt; do seed previs "$(basename "$f")" < "$f"; done
  printf 'b\t1e-3\r\n' | seed shape two
  for g in examples/tea/*.pcfg examples/firmware/*.pcfg; do seed pcfg "$(basename "$g")" < "$g"; done
  printf "S -> S [0.999] | 'a' [0.001]\n" | seed pcfg cycle
  printf "S -> A 'b' [0.3] | 'b' [0.7]\nA -> 'a' [1.0]\nT -> 'c' [0.5] | U [0.5]\nU -> U 'x' [1.0]\n" | seed pcfg unreach
  printf "E -> [0.3] | 'a' E [0.7]\n" | seed pcfg eps
  for p in 0.5 1e-30 3.5E+2 0 9.9e99999 1e-99999 .25 1.; do printf '%s' "$p" | seed prob "p$p"; done
  # models the tool learns (strokes from the $1 logs when there)
  xml_to_txt() { sed -n 's/.*<Point X="\([-0-9.]*\)" Y="\([-0-9.]*\)".*/\1 \2/p' "$1"; }
  k=0
  for x in $( [ -d "$data/strokes" ] && find "$data/strokes" -name '*.xml' | sort | awk 'NR % 200 == 1' | head -n 6); do
    k=$((k + 1)); xml_to_txt "$x" > "$s/st$k.txt"
    seed strokes "st$k" < "$s/st$k.txt"
  done
  if [ "$k" -lt 2 ]; then
    printf '0 0\n1 1\n2 0\n3 1\n' > "$s/st1.txt"; printf '0 0\n1 -1\n2 0\n' > "$s/st2.txt"; k=2
    seed strokes st1 < "$s/st1.txt"; seed strokes st2 < "$s/st2.txt"
  fi
  printf '# c\n1e3 -2.5\n\t3 4 # x\n' | seed strokes own
  "$inv" learn -o "$s/strokes.model" "$s/st1.txt:a" "$s/st2.txt:b" 2>/dev/null && seed model strokes < "$s/strokes.model"
  "$inv" learn -o "$s/strokes_rel.model" --reject rel:2 "$s/st1.txt:a" "$s/st2.txt:b" "$s/st1.txt:a" 2>/dev/null &&
    { cat "$s/strokes_rel.model"; printf '\n%%%%\n'; head -c 256 /dev/urandom; } | seed model strokes_rel
  if [ -f "$s/train_wave_1.bvh" ]; then
    "$inv" learn -o "$s/pose.model" "$s/train_wave_1.bvh:wave" "$s/train_wave_2.bvh:wave" \
      "$s/train_raise_1.bvh:raise" "$s/train_raise_2.bvh:raise" 2>/dev/null &&
      { cat "$s/pose.model"; printf '\n%%%%\n'; head -c 512 /dev/urandom; } | seed model pose
    for m in wave raise; do
      "$inv" render "$s/train_${m}_1.bvh" --camera 150,80,60,160,120:0,100,340:0,95,0 --textured --noise 2 \
        -o "$s/$m.y4m" 2>/dev/null
    done
    "$inv" learn -o "$s/flow.model" --grid 10x8 --cells 3x2 "$s/wave.y4m:wave" "$s/raise.y4m:raise" 2>/dev/null &&
      { cat "$s/flow.model"; printf '\n%%%%\n'; head -c 64 /dev/urandom; } | seed model flow
    "$inv" learn-primitives -o "$s/prim.model" "$s/train_wave_1.bvh:wave" "$s/train_raise_1.bvh:raise" \
      "$s/other.bvh:other" >/dev/null 2>&1 && seed prim learned < "$s/prim.model"
    "$inv" segment "$s/sequence.bvh" --primitives "$s/prim.model" -o "$s/seq.lat" 2>/dev/null && seed lattice seq < "$s/seq.lat"
    # small videos: mono, 4:2:0 (a background), one cut short
    "$inv" render "$s/arm.bvh" --camera 40,16,12,32,24:0,5,60:0,5,0 -o "$s/a.y4m" 2>/dev/null && seed y4m mono < "$s/a.y4m"
    "$inv" render "$s/arm.bvh" --camera 40,16,12,32,24:0,5,60:0,5,0 --background "$s/a.y4m" -o "$s/c.y4m" 2>/dev/null &&
      seed y4m c420 < "$s/c.y4m"
    [ -f "$s/c.y4m" ] && head -c 900 "$s/c.y4m" | seed y4m cut
  fi
  printf 'YUV4MPEG2 W4 H2 F30000:1001 Ip A1:1 C420paldv XYSCSS=420\nFRAME\n12345678abcd\nFRAME Ixyz\n12345678abcd\n' | seed y4m hand
  [ -d "$data/mocap" ] && for f in $(echo "$bvhs" | head -n 2); do
    "$inv" learn-primitives -o "$s/p2.model" "$f:x" >/dev/null 2>&1 && seed prim "$(basename "$f")" < "$s/p2.model"
  done
  # PGM/PPM: small whole images and the head of real frames
  { printf 'P5\n4 2\n255\n'; printf '\001\002\003\004\005\006\007\010'; } | seed pnm p5
  { printf 'P6\n# c\n2 1\n65535\n'; printf '\000\001\000\002\000\003\377\377\000\000\001\000'; } | seed pnm p6_16
  printf 'P2\n2 2\n255\n0 1\n2 255\n' | seed pnm p2
  printf 'P3\n1 1\n255\n1 2 3\n' | seed pnm p3
  [ -d "$data/middlebury" ] && for f in $(find "$data/middlebury" -name '*.pgm' | sort | head -n 3); do
    head -c 8192 "$f" | seed pnm "$(basename "$(dirname "$f")")"
  done
  # WAV: 16-bit mono with an odd-sized LIST chunk before fmt; 32-bit float stereo
  printf 'RIFF\102\000\000\000WAVELIST\005\000\000\000INFOx\000fmt \020\000\000\000\001\000\001\000\100\037\000\000\200\076\000\000\002\000\020\000data\020\000\000\000\001\000\377\177\000\200\012\000\366\377\000\100\000\300\123\000' | seed wav pcm16_list
  printf 'RIFF\054\000\000\000WAVEfmt \020\000\000\000\003\000\002\000\100\037\000\000\000\372\000\000\010\000\040\000data\010\000\000\000\000\000\000\077\000\000\000\277' | seed wav float_stereo
  for l in examples/tea/*.lat; do seed lattice "$(basename "$l")" < "$l"; done
  printf '# c\na:0.5 b:1e-30\n\nb:1e-99999 a:9.9e99999\n' | seed lattice hand
  printf '0 1 2 3 0 0 0 0 0 0\n12 1 2 3 10 0 0 5 0 0 # c\n' | seed keyframes two
  printf '# c\n\n7 -1.5 2e1 3 -10 20 30 1 2 3\n' | seed keyframes three
  printf 'Base 80 60\nUpper Arm_end 130 60\n# c\nUpper Arm 100.5 60 # x\n' | seed points arm
  printf '10 10\n20.5 30\n# c\n  -3 4e1\n' | seed flowpts pts
  # the command line's strings: the first byte chooses the parser
  { printf '\000'; printf '%s' '300,160,120,320,240:0,100,340:0,95,0'; } | seed args camera
  { printf '\000'; printf '%s' '200,80,60,160,120:0,5,60:0,5,0'; } | seed args camera2
  { printf '\001'; printf '%s' '80,0,160,240'; } | seed args roi
  { printf '\002'; printf '%s' '10x12'; } | seed args grid
  { printf '\003'; printf '%s' '1:20'; } | seed args frames
  { printf '\003'; printf '%s' ':5'; } | seed args frames2
  { printf '\004'; printf '%s' '-3'; } | seed args int
  { printf '\005'; printf '%s' '1.5e2'; } | seed args double
  { printf '\006'; printf '%s' 'gpiochip0:17:pulse=250:active-low'; } | seed args gpio
  { printf '\006'; printf '%s' '/dev/gpiochip1:LED:latch:uapi'; } | seed args gpio2
  { printf '\007'; printf '%s' 'wave'; } | seed args label
  { printf '\010'; printf '%s' '<b&a> "x" \303\251'; } | seed args xml
  { printf '\011'; printf '%s' '+0042'; } | seed args num
  rm -rf "$s"
}
make_seeds

# ---- build and run ---------------------------------------------------------------
status=0
run_one() { # NAME
  t=$1
  log="$F/$t.log"
  mkdir -p "$F/corpus/$t" "$F/findings/$t"
  if ! link_target "$t" > "$F/$t.build.log" 2>&1; then
    cat "$F/$t.build.log"; echo "fuzz: $t: does not build"; return 1
  fi
  nice -n 19 "$F/$t" -max_total_time="$secs" -print_final_stats=1 -timeout=20 -rss_limit_mb=2048 -max_len=65536 \
    -artifact_prefix="$F/findings/$t/" "$F/corpus/$t" "$F/seeds/$t" > "$log" 2>&1
  rc=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  secs_done=$(sed -n 's/^Done \([0-9]*\) runs in \([0-9]*\) second.*/\2/p' "$log" | tail -n 1)
  ncorp=$(ls "$F/corpus/$t" | wc -l)
  if [ "$rc" -eq 0 ]; then
    echo "fuzz: $t: ${runs:-?} runs in ${secs_done:-$secs} s, corpus $ncorp inputs, no finding"
  else
    echo "fuzz: $t: FINDING (exit $rc) after ${runs:-?} runs; reproducer: $(ls "$F/findings/$t" | head -n 1)"
    grep -E 'ERROR|runtime error|SUMMARY|deadly|#[0-9] ' "$log" | head -n 25
    return 1
  fi
}
running=0
pids=""
for t in $targets; do
  if [ "$par" -le 1 ]; then
    run_one "$t" || status=1
  else
    ( run_one "$t" ) > "$F/$t.out" 2>&1 &
    pids="$pids $!:$t"
    running=$((running + 1))
    if [ "$running" -ge "$par" ]; then
      for pt in $pids; do wait "${pt%%:*}" || status=1; cat "$F/${pt#*:}.out"; done
      pids=""; running=0
    fi
  fi
done
for pt in $pids; do wait "${pt%%:*}" || status=1; cat "$F/${pt#*:}.out"; done
[ "$status" -eq 0 ] && echo "fuzz: every target ran $secs s without a finding"
exit "$status"
