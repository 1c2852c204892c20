/*
 * cli.h - shared helpers of the invanim command-line tool (examples/invanim).
 * Each subcommand lives in its own file and is a readable use of the API.
 */
#ifndef IA_CLI_H
#define IA_CLI_H

#include <stdio.h>

#include "invanim.h"

/* Subcommands: return the process exit status. */
int ia_cmd_flow(int argc, char **argv);
int ia_cmd_demo(int argc, char **argv);

/* Strict number parsing: the whole string must be a number in range;
 * otherwise print "invanim SUB: FLAG: ..." and return 0. */
int cli_int(const char *sub, const char *flag, const char *s, long lo, long hi, int *out);
int cli_double(const char *sub, const char *flag, const char *s, double lo, double hi, double *out);
/* The value after argv[*i], or an error if it is missing. */
const char *cli_value(const char *sub, int argc, char **argv, int *i);
/* Monotonic microseconds. */
double cli_now_us(void);
/* 1 if argv holds -h or --help. */
int cli_wants_help(int argc, char **argv);

#endif
