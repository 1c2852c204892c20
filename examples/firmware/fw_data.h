/*
 * examples/firmware/fw_data.h - what the generated data file
 * (mkdata.c's fw_data.c) defines: the clip's frames in flash (section
 * .fw_frames, so the pipeline's own flash can be told apart), the flow
 * model as a flash image of the parsed struct, the grammars as text.
 */
#ifndef FW_DATA_H
#define FW_DATA_H

#include <stddef.h>
#include <stdint.h>

#include "invanim.h"

extern const int fw_width, fw_height, fw_nframes, fw_first_frame, fw_every;
extern const int fw_roi[4];
extern const uint8_t fw_frames[];           /* fw_nframes * fw_width * fw_height */
/* The parsed model's bytes (the first member, which the initializer
 * fills), read as the struct. */
typedef union fw_model_image {
    unsigned char bytes[sizeof(ia_rec_model)];
    ia_rec_model m;
} fw_model_image;
extern const fw_model_image fw_model;
#define FW_GRAMMARS 2
extern const char *const fw_grammar_name[FW_GRAMMARS];
extern const char *const fw_grammar_text[FW_GRAMMARS];

#endif
