#!/bin/sh
# make cross: the core on small ARM targets, and the unit tests on 32-bit ARM.
#
# Usage: tests/cross.sh ARM_CC ARM_SIZE ARM_NM QEMU_ARM "TEST_NAMES" [BUILD_DIR [MAKE]]
#
#   1. invanim.c for Cortex-M0 and Cortex-M4 (-Os, no FPU, soft-float ABI),
#      -Werror; the fixed build may reference no heap, no stdio, no libm and
#      no floating-point helper.  text/data/bss of both.
#   2. The Lucas-Kanade part's Cortex-M4 code: the section 6-7 functions and
#      the helpers they reach, from the -ffunction-sections object and from a
#      --gc-sections link of a program calling only ia_pyramid_build and
#      ia_lk_track; at most LK_BUDGET (8192) and LK_LINK_BUDGET (the same)
#      bytes.
#   3. Every tests/test_*.c that builds against newlib (rdimon semihosting)
#      runs under qemu-arm on a Cortex-A9.  Semihosting passes no
#      environment, so each test runs in a directory laid out so that the
#      harness's defaults (build/oracle, ../shared/data) resolve: the oracle
#      is written fresh by the host float build (made with MAKE, default
#      make) into BUILD_DIR/cross/oracle.  Tests that need POSIX beyond
#      newlib (test_ports: dirent, system) fail to build and are skipped.
#
# Missing arm-none-eabi-gcc or qemu-arm: "skipped: ..." and exit 0.
# Exit status non-zero on any failure.  The last line is "N passed, N failed".

ARM_CC=${1:-arm-none-eabi-gcc}
ARM_SIZE=${2:-arm-none-eabi-size}
ARM_NM=${3:-arm-none-eabi-nm}
QEMU_ARM=${4:-qemu-arm}
TEST_NAMES=${5:-}
BUILD=${6:-build}
MAKE=${7:-make}
LK_BUDGET=${LK_BUDGET:-8192}           # LK code, object level
LK_LINK_BUDGET=${LK_LINK_BUDGET:-$LK_BUDGET} # LK-only program's text
TEST_TIMEOUT=${TEST_TIMEOUT:-900}

if [ -z "$TEST_NAMES" ]; then
  TEST_NAMES=$(for f in tests/test_*.c; do basename "$f" .c; done)
fi

have() { command -v "$1" >/dev/null 2>&1; }

if ! have "$ARM_CC"; then
  echo "cross: skipped: $ARM_CC not found (Debian: apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi)"
  exit 0
fi
for t in "$ARM_SIZE" "$ARM_NM"; do
  if ! have "$t"; then echo "cross: skipped: $t not found (binutils-arm-none-eabi)"; exit 0; fi
done

X="$BUILD/cross"
rm -rf "$X"
mkdir -p "$X" || exit 1
status=0
fail() { echo "cross: FAIL: $*"; status=1; }

WARN="-std=c99 -Wall -Wextra -Wpedantic -Werror"
MCU="-Os -ffunction-sections -fdata-sections"
M0="-mcpu=cortex-m0 -mthumb -mfloat-abi=soft"
M4="-mcpu=cortex-m4 -mthumb -mfloat-abi=soft"
M4F="-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16"

# ---- 1. Cortex-M0 / Cortex-M4 builds of the core --------------------------
echo "== cross: core for Cortex-M0 and Cortex-M4 ($ARM_CC $($ARM_CC -dumpversion))"
echo "   flags: $WARN $MCU"
for cpu in m0 m4; do
  case $cpu in m0) fl=$M0 ;; *) fl=$M4 ;; esac
  if ! $ARM_CC $WARN $MCU $fl -I. -c invanim.c -o "$X/invanim_$cpu.o" 2>"$X/invanim_$cpu.log"; then
    cat "$X/invanim_$cpu.log"; fail "invanim.c does not build for cortex-$cpu"; continue
  fi
  cat "$X/invanim_$cpu.log"
done
# The float core (the oracle) on an M4F with its single-precision FPU.
if $ARM_CC $WARN $MCU $M4F -DINVANIM_FLOAT -I. -c invanim.c -o "$X/invanim_m4f_float.o" 2>"$X/invanim_m4f.log"; then
  echo "   float core (-DINVANIM_FLOAT) builds for cortex-m4 with fpv4-sp-d16: ok"
else
  cat "$X/invanim_m4f.log"; fail "the float core does not build for cortex-m4f"
fi

# Undefined symbols of the fixed build.  Forbidden: heap, stdio, libm, any
# floating-point helper.  Allowed: <string.h> and libgcc's integer helpers;
# anything else is reported and fails too (the core is freestanding).
check_undef() { # OBJ LABEL
  $ARM_NM -u "$1" | awk '{print $NF}' | sort -u > "$1.undef"
  bad=0
  while read -r s; do
    case "$s" in
      malloc|calloc|realloc|free|_malloc_r|_calloc_r|_realloc_r|_free_r|aligned_alloc|posix_memalign|memalign|sbrk|_sbrk)
        why="heap" ;;
      printf|fprintf|sprintf|snprintf|vprintf|vfprintf|vsprintf|vsnprintf|puts|fputs|putchar|fputc|putc|fopen|fclose|fread|fwrite|fflush|fseek|ftell|fgets|fgetc|getc|getchar|scanf|sscanf|fscanf|perror|remove|rename|tmpfile|stdin|stdout|stderr|_impure_ptr|_global_impure_ptr|__sF|iprintf|fiprintf|siprintf|_write|_read|_open|_close|write|read|open|close)
        why="stdio / OS" ;;
      __aeabi_f*|__aeabi_d*|__aeabi_cf*|__aeabi_cd*|__aeabi_i2f|__aeabi_ui2f|__aeabi_l2f|__aeabi_ul2f|__aeabi_i2d|__aeabi_ui2d|__aeabi_l2d|__aeabi_ul2d|__*sf[0-9]|__*df[0-9]|__*sf|__*df|__float*|__fix*|__extendsfdf2|__truncdfsf2|__aeabi_h2f|__aeabi_f2h)
        why="floating-point helper" ;;
      sqrt|sqrtf|sin|sinf|cos|cosf|tan|tanf|asin|asinf|acos|acosf|atan|atanf|atan2|atan2f|exp|expf|exp2|exp2f|log|logf|log2|log2f|log10|log10f|pow|powf|floor|floorf|ceil|ceilf|fabs|fabsf|fmod|fmodf|round|roundf|lround|lroundf|lrint|lrintf|rint|rintf|trunc|truncf|hypot|hypotf|cbrt|cbrtf|frexp|ldexp|modf|sinh|cosh|tanh|__errno|errno)
        why="libm" ;;
      memcpy|memset|memmove|memcmp|memchr|str*|__aeabi_memcpy*|__aeabi_memmove*|__aeabi_memset*|__aeabi_memclr*)
        continue ;;
      __aeabi_idiv|__aeabi_uidiv|__aeabi_idivmod|__aeabi_uidivmod|__aeabi_ldivmod|__aeabi_uldivmod|__aeabi_lmul|__aeabi_llsl|__aeabi_llsr|__aeabi_lasr|__aeabi_lcmp|__aeabi_ulcmp|__clz*|__ctz*|__popcount*|__ffs*|__bswap*|__gnu_thumb1_case_*|__aeabi_unwind_cpp_pr*)
        continue ;;
      *) why="not freestanding (unexpected external)" ;;
    esac
    echo "   $2 references $s: $why"
    bad=1
  done < "$1.undef"
  [ "$bad" -eq 0 ]
}

tot_t=0; tot_d=0; tot_b=0
printf '   %-26s %8s %8s %8s\n' "build" text data bss
for cpu in m0 m4; do
  o="$X/invanim_$cpu.o"
  [ -f "$o" ] || continue
  set -- $($ARM_SIZE "$o" | awk 'NR == 2 {print $1, $2, $3}')
  printf '   %-26s %8d %8d %8d\n' "cortex-$cpu fixed (-Os)" "$1" "$2" "$3"
  tot_t=$((tot_t + $1)); tot_d=$((tot_d + $2)); tot_b=$((tot_b + $3))
  if check_undef "$o" "cortex-$cpu"; then
    echo "   cortex-$cpu externals: $(tr '\n' ' ' < "$o.undef")(no heap, stdio, libm or float helper)"
  else
    fail "cortex-$cpu fixed build references forbidden symbols"
  fi
done
printf '   %-26s %8d %8d %8d\n' "total (m0 + m4)" "$tot_t" "$tot_d" "$tot_b"

# ---- 2. The Lucas-Kanade part's Cortex-M4 code ---------------------------
echo "== cross: Lucas-Kanade code size on Cortex-M4 (budget $LK_BUDGET bytes)"
o4="$X/invanim_m4.o"
if [ -f "$o4" ]; then
  # Functions of sections 6-7: those defined between the "6." banner and the
  # next section after 7 (or the end), in invanim.c with its #included
  # fragments laid in place; plus the names that belong there should the
  # banners change.
  awk 'function lay(f,   l) {
         while ((getline l < f) > 0) {
           if (l ~ /^#include "[^"]*\.inc"/) { split(l, q, "\""); lay(q[2]) } else print l
         }
         close(f)
       }
       BEGIN { lay("invanim.c") }' |
  awk '/^ \* [0-9]+\. / { sec = $2 + 0 }
       sec >= 6 && sec <= 7 && /^[A-Za-z_]/ && match($0, /ia_[A-Za-z0-9_]*[ ]*\(/) {
         s = substr($0, RSTART, RLENGTH); sub(/[ ]*\($/, "", s); print s }' |
  sort -u > "$X/lk_flow_names"
  [ -s "$X/lk_flow_names" ] || echo "   (no section 6-7 banners found in invanim.c: names by pattern only)"
  $ARM_NM --size-sort -S "$o4" | awk '$3 ~ /^[Tt]$/ {print $4, $2}' | sort > "$X/m4_funcs"
  is_lean() { # NAME: section 18's lean tracker, counted on its own
    case "$1" in ia_lk_track_u8|ia_pyramid_u8_*|ia__lk8_*|ia__pyr_down_u8) return 0 ;; esac
    return 1
  }
  is_flow() { # NAME
    is_lean "$1" && return 1
    grep -qx "$1" "$X/lk_flow_names" && return 0
    case "$1" in
      ia_pyramid_*|ia_scharr|ia_image_sample|ia_lk_*|ia__lk_*|ia__pyr_*|ia__bilin_*|ia__fill_border|ia__reflect101|ia__scharr_padded|ia__mulhi) return 0 ;;
    esac
    return 1
  }

  # The link-level program: calls only ia_pyramid_build and ia_lk_track,
  # every argument read from volatile memory so nothing folds away.
  cat > "$X/lk_only.c" <<'EOF'
#include "invanim.h"
void Reset_Handler(void);
ia_image *volatile lk_img;
void *volatile lk_mem;
ia_pyramid *volatile lk_pyr;
ia_point *volatile lk_pts;
uint8_t *volatile lk_st;
ia_fix *volatile lk_err;
ia_lk_params *volatile lk_par;
volatile int lk_n, lk_levels, lk_win;
volatile size_t lk_bytes;
volatile ia_status lk_rc;
void Reset_Handler(void)
{
    lk_rc = ia_pyramid_build(&lk_pyr[0], lk_img, lk_levels, lk_win, IA_PYR_DERIVS, lk_mem, lk_bytes);
    lk_rc = ia_pyramid_build(&lk_pyr[1], lk_img + 1, lk_levels, lk_win, 0, lk_mem, lk_bytes);
    lk_rc = ia_lk_track(&lk_pyr[0], &lk_pyr[1], lk_pts, lk_pts + lk_n, lk_st, lk_err, lk_n, lk_par);
    for (;;) {}
}
EOF
  if $ARM_CC $WARN $MCU $M4 -I. -c "$X/lk_only.c" -o "$X/lk_only.o" &&
     $ARM_CC $M4 -nostartfiles -Wl,--gc-sections -Wl,-e,Reset_Handler \
       -Wl,-Map,"$X/lk_only.map" -o "$X/lk_only.elf" "$X/lk_only.o" "$o4" -lc -lgcc; then
    $ARM_NM -S --size-sort "$X/lk_only.elf" | awk '$3 ~ /^[TtWw]$/ {print $4, $2}' | sort > "$X/lk_elf_funcs"
  else
    fail "the LK-only program does not link"
    : > "$X/lk_elf_funcs"
  fi

  flow=0; helpers=0; lean=0; flist=""; hlist=""; llist8=""
  while read -r name hex; do
    sz=$(printf '%d' "0x$hex")
    if is_lean "${name%%.*}"; then
      lean=$((lean + sz)); llist8="$llist8 $name($sz)"
    elif is_flow "${name%%.*}"; then
      flow=$((flow + sz)); flist="$flist $name($sz)"
    elif grep -q "^$name " "$X/lk_elf_funcs"; then
      helpers=$((helpers + sz)); hlist="$hlist $name($sz)"
    fi
  done < "$X/m4_funcs"
  echo "   sections 6-7 functions (object, -Os):$flist"
  echo "     = $flow bytes"
  echo "   shared helpers they reach:$hlist"
  echo "     = $helpers bytes"
  objfig=$((flow + helpers))
  echo "   LK code, object level: $objfig bytes (budget $LK_BUDGET)"
  echo "   the lean tracker for small boards (section 18, not in the figure above):$llist8 = $lean bytes"
  [ "$objfig" -le "$LK_BUDGET" ] || fail "LK object code $objfig > $LK_BUDGET bytes"

  if [ -s "$X/lk_elf_funcs" ]; then
    set -- $($ARM_SIZE "$X/lk_only.elf" | awk 'NR == 2 {print $1, $2, $3}')
    elf_t=$1; elf_d=$2; elf_b=$3
    core=0; lib=0; own=0; llist=""
    while read -r name hex; do
      sz=$(printf '%d' "0x$hex")
      if grep -q "^$name " "$X/m4_funcs"; then core=$((core + sz))
      elif [ "$name" = Reset_Handler ]; then own=$((own + sz))
      else lib=$((lib + sz)); llist="$llist $name($sz)"
      fi
    done < "$X/lk_elf_funcs"
    echo "   LK-only program (ia_pyramid_build + ia_lk_track, --gc-sections, no startup files):"
    echo "     text $elf_t, data $elf_d, bss $elf_b bytes: invanim functions $core, libc/libgcc $lib ($llist ), caller $own, rest (rodata, padding) $((elf_t - core - lib - own))"
    echo "   LK code, linked: $elf_t bytes text (budget $LK_LINK_BUDGET)"
    [ "$elf_t" -le "$LK_LINK_BUDGET" ] || fail "LK linked text $elf_t > $LK_LINK_BUDGET bytes"
  fi
else
  echo "   not measured: no cortex-m4 object (its build failed above)"
fi

# ---- 3. Unit tests on 32-bit ARM under qemu-arm ---------------------------
echo "== cross: unit tests on 32-bit ARM (cortex-a9, newlib rdimon semihosting, qemu-arm)"
if ! have "$QEMU_ARM"; then
  echo "cross: skipped: $QEMU_ARM not found (Debian: apt-get install qemu-user); unit tests not run on ARM"
  [ "$status" -eq 0 ] && echo "cross: ok (builds and sizes; ARM tests skipped)"
  exit "$status"
fi
if ! printf 'int main(void){return 0;}\n' > "$X/probe.c" ||
   ! $ARM_CC --specs=rdimon.specs -mcpu=cortex-a9 -o "$X/probe.elf" "$X/probe.c" 2>/dev/null; then
  echo "cross: skipped: $ARM_CC cannot link with --specs=rdimon.specs (libnewlib-arm-none-eabi missing?); unit tests not run on ARM"
  exit "$status"
fi

ABS_X=$(cd "$X" && pwd)
ABS_TOP=$(pwd)
# Run directory: run/build/oracle -> the fresh oracle; ../shared -> the
# project's ../shared (test data), so relative defaults resolve.
mkdir -p "$X/oracle" "$X/run/build" "$X/tests"
ln -s "$ABS_X/oracle" "$X/run/build/oracle"
[ -d ../shared ] && ln -s "$(cd ../shared && pwd)" "$X/shared"

# POSIX calls newlib lacks but the ports use (for writing files): stand-ins.
cat > "$X/posix_shim.c" <<'EOF'
#include <errno.h>
int fsync(int fd);
int fsync(int fd) { (void)fd; errno = EINVAL; return -1; }
EOF
TFLAGS="--specs=rdimon.specs -mcpu=cortex-a9 -O2 -std=c99 -Wall -Wextra -Wpedantic -I. -Iport -D_POSIX_C_SOURCE=200809L"
$ARM_CC $TFLAGS -c invanim.c -o "$X/tests/invanim.o" || fail "invanim.c does not build for cortex-a9"
pobj=""
for p in port/*.c; do
  [ -f "$p" ] || continue
  po="$X/tests/$(basename "$p" .c).o"
  $ARM_CC $TFLAGS -c "$p" -o "$po" || { fail "$p does not build for cortex-a9"; continue; }
  pobj="$pobj $po"
done
$ARM_CC $TFLAGS -c "$X/posix_shim.c" -o "$X/tests/posix_shim.o" || fail "posix shim"

pass=0; failed=0; skipped=0; ran=0
for t in $TEST_NAMES; do
  src="tests/$t.c"
  [ -f "$src" ] || { fail "$src not found"; continue; }
  if ! $ARM_CC $TFLAGS -o "$X/tests/$t.elf" "$src" "$X/tests/invanim.o" $pobj "$X/tests/posix_shim.o" -lm \
       >"$X/tests/$t.build.log" 2>&1; then
    why=$(grep -m1 -E 'error|undefined reference' "$X/tests/$t.build.log" | sed 's/^[^ ]* //')
    echo "   $t: skipped: does not build against newlib ($why)"
    skipped=$((skipped + 1))
    continue
  fi
  # The fixed build compares with the float oracle: write it fresh on the host.
  if ! $MAKE --no-print-directory "$BUILD/tests/${t}_float" >"$X/tests/$t.host.log" 2>&1; then
    cat "$X/tests/$t.host.log"; fail "host float build of $t"; continue
  fi
  (cd "$X/run" && IA_ORACLE_DIR=build/oracle "$ABS_TOP/$BUILD/tests/${t}_float" >"$ABS_X/tests/$t.host.out" 2>&1)
  tail -n 1 "$X/tests/$t.host.out" | sed 's/^/   host oracle: /'
  start=$(date +%s)
  if have timeout; then TO="timeout $TEST_TIMEOUT"; else TO=; fi
  (cd "$X/run" && $TO "$QEMU_ARM" -cpu cortex-a9 "$ABS_X/tests/$t.elf" >"$ABS_X/tests/$t.out" 2>"$ABS_X/tests/$t.err")
  rc=$?
  secs=$(( $(date +%s) - start ))
  grep -E 'FAIL|skipped|cannot|no float oracle' "$X/tests/$t.err" | head -n 20 | sed 's/^/   /'
  last=$(tail -n 1 "$X/tests/$t.out")
  p=$(printf '%s\n' "$last" | sed -n 's/.* \([0-9][0-9]*\) passed.*/\1/p')
  f=$(printf '%s\n' "$last" | sed -n 's/.* \([0-9][0-9]*\) failed.*/\1/p')
  s=$(printf '%s\n' "$last" | sed -n 's/.* \([0-9][0-9]*\) skipped.*/\1/p')
  if [ -z "$p" ] || [ -z "$f" ]; then
    echo "   $t (arm): crashed or printed no summary (exit $rc, ${secs}s)"
    tail -n 5 "$X/tests/$t.err" | sed 's/^/   /'
    failed=$((failed + 1)); fail "$t on ARM"; continue
  fi
  if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then f=1; echo "   $t (arm): exit $rc"; fi
  echo "   arm: $last (${secs}s)"
  ran=$((ran + 1))
  pass=$((pass + p)); failed=$((failed + f)); skipped=$((skipped + ${s:-0}))
  [ "$f" -eq 0 ] || fail "$t on ARM: $f failed"
done
[ "$ran" -gt 0 ] || fail "no unit test ran on ARM"

[ "$status" -eq 0 ] && echo "cross: ok"
if [ "$skipped" -gt 0 ]; then
  echo "cross: $pass passed, $failed failed, $skipped skipped"
else
  echo "cross: $pass passed, $failed failed"
fi
exit "$status"
