/* meshseq's C API: compression of animated triangle meshes with fixed
 * connectivity into .msq files, for engines and other languages (C99 and
 * C++). It is a thin layer over the C++ API of meshseq/meshseq.h, whose
 * comments say more about each option and field.
 *
 * Conventions, everywhere below:
 * - Errors: a function that can fail returns an msq_status. MSQ_OK (0) is
 *   success; on any other code, msq_last_error() holds one line naming the
 *   place ("walk.msq: GOF 3 (offset 81236): ..."), and the function's
 *   outputs are left as they were. No C++ exception crosses this API.
 * - Pointers: a NULL where an object is required is MSQ_INVALID_ARGUMENT,
 *   never a crash. Sizes are checked against the counts they must match.
 * - Memory: each function says who owns what it takes and gives. Memory the
 *   library hands over is freed with msq_free(); pointers into a decoder's
 *   memory are valid for as long as the function says, never longer than
 *   the decoder.
 * - Positions: float32, frame after frame; frame k is vertex_count x 3
 *   floats (x y z of vertex 0, of vertex 1, ...). A sequence of F frames and
 *   V vertices is F x V x 3 floats. Faces: 3 vertex indices per triangle.
 * - Untrusted input: a .msq may be truncated, corrupted or hostile; the
 *   decoder checks every count against its limits and the bytes present
 *   before allocating, and verifies every chunk's CRC.
 * - Threads: msq_last_error() is per thread. A decoder is used by one thread
 *   at a time (it may run worker threads of its own); distinct decoders and
 *   concurrent msq_encode() calls are independent.
 */
#ifndef MESHSEQ_MESHSEQ_C_H_
#define MESHSEQ_MESHSEQ_C_H_

#include <stddef.h>
#include <stdint.h>

#include "meshseq/version.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------
 * Errors */

typedef enum msq_status {
  MSQ_OK = 0,
  MSQ_INVALID_ARGUMENT = 1, /* the caller asked for something impossible */
  MSQ_IO_ERROR = 2,         /* open/read/write/rename failed */
  MSQ_CORRUPT = 3,          /* the bytes are not a valid .msq */
  MSQ_TRUNCATED = 4,        /* the input ends early */
  MSQ_UNSUPPORTED = 5,      /* valid but not handled (format version, feature) */
  MSQ_LIMIT_EXCEEDED = 6,   /* valid but beyond a limit (msq_decode_options) */
  MSQ_OUT_OF_MEMORY = 7,    /* within the limits, but memory could not be had */
  MSQ_INTERNAL = 8          /* a bug in meshseq */
} msq_status;

/* "ok", "invalid argument", "i/o error", "corrupt", ... for an msq_status
 * value (static storage; "unknown" for any other int). */
const char* msq_status_name(int status);

/* The message of this thread's last call that returned an msq_status: ""
 * after MSQ_OK, else one line. Library-owned, valid until this thread's next
 * call into the library. */
const char* msq_last_error(void);

/* The library's version, "MAJOR.MINOR.PATCH" (static storage); compare with
 * MESHSEQ_VERSION_STRING, the headers' version. */
const char* msq_version(void);

/* Frees memory the library handed over (msq_encode's output). NULL is
 * ignored. */
void msq_free(void* memory);

/* ------------------------------------------------------------------------
 * Encoding */

typedef enum msq_profile {
  MSQ_PROFILE_DEFAULT = 0, /* the best coder meshseq has */
  MSQ_PROFILE_PAPER = 1    /* exactly the paper's coder (its bitstream is frozen) */
} msq_profile;

typedef enum msq_transform {
  MSQ_TRANSFORM_AUTO = 0,    /* the profile's: KLT for the default profile, lifting for the paper's */
  MSQ_TRANSFORM_LIFTING = 1, /* the (2,0) lifting over GOFs (format version 2) */
  MSQ_TRANSFORM_KLT = 2      /* a trajectory KLT per window of frames (format version 3) */
} msq_transform;

typedef enum msq_rate_plan {
  MSQ_RATE_PLAN_AUTO = 0,     /* SEQUENCE for the default profile, GOF for paper */
  MSQ_RATE_PLAN_SEQUENCE = 1, /* one multiplier planned over the sequence */
  MSQ_RATE_PLAN_GOF = 2       /* each GOF the budget of its frames */
} msq_rate_plan;

/* The options of `meshseq encode`. Fill with msq_encode_options_init() (the
 * tool's defaults), then change what you need. The enumerations are held
 * as int32_t so that any value a caller stores is refused cleanly
 * (MSQ_INVALID_ARGUMENT). */
typedef struct msq_encode_options {
  int32_t profile; /* an msq_profile */
  /* Rate control: target_bpvf > 0 is a rate in bits per vertex per frame
   * (every byte of the file counted), target_kg > 0 a KG error in percent
   * (not both); with both 0, every subband gets one quantizer step, the first
   * frame's bounding-box diagonal x 2^-quality. */
  double target_bpvf; /* (0, 1000), 0: none */
  double target_kg;   /* (0, 100), 0: none */
  double quality;     /* (-30, 40), default 10 */
  int32_t rate_plan;  /* an msq_rate_plan */
  uint32_t gof;       /* frames per GOF, a multiple of 2^levels; 0: one GOF (default 32) */
  uint32_t levels;    /* temporal lifting levels, 0..10 (default 4) */
  uint32_t clusters;  /* displacement clusters per frame, 1..64; 0: the profile's default */
  int compensation;   /* nonzero: geometry compensation (default 1) */
  /* Nonzero: send the permutation that restores the input vertex order
   * (default 1); else the decoded vertices come in the coder's order. */
  int keep_vertex_order;
  int keep_model;    /* nonzero: keep the bit allocation's model in the file */
  uint32_t threads;  /* 0 one per core, n at most n; the output does not depend on it */
  int32_t transform; /* an msq_transform (default MSQ_TRANSFORM_AUTO); gof, levels, clusters and
                      * compensation apply to the lifting only */
  uint32_t window;   /* KLT: frames per window, 1..256; 0: nearly equal windows of at most 256 */
} msq_encode_options;

void msq_encode_options_init(msq_encode_options* options);

/* What the sequence to encode is. */
typedef struct msq_sequence_info {
  uint32_t frame_count;
  uint32_t vertex_count;
  double frame_rate; /* frames per second, 0 if unknown */
  double start_time; /* of the first frame, in the source's unit (kept, not used) */
} msq_sequence_info;

/* What an encode did. */
typedef struct msq_encode_result {
  uint64_t bytes; /* of the file */
  double bpvf;    /* 8 bytes / (vertices x frames) */
  /* The error of the reconstruction, which is bit for bit what decoding the
   * file gives: 100 ||G - G'|| / ||G - E(G)||, the root mean square vertex
   * error, the largest coordinate difference, and 20 log10(first frame's
   * bounding-box diagonal / rmse) (+inf when exact). */
  double kg_error_percent;
  double rmse;
  double max_abs_error;
  double psnr_db;
  double seconds;
  uint32_t attempts; /* GOF encodings, the rate control's retries included */
} msq_encode_result;

/* Encodes info->frame_count frames of info->vertex_count vertices.
 *   positions  caller-owned, frame_count x vertex_count x 3 finite floats
 *   faces      caller-owned, face_count x 3 indices < vertex_count (checked);
 *              NULL when face_count is 0 (a point cloud: no face is coded)
 *   options    caller-owned; NULL: the defaults of msq_encode_options_init
 *   out_data   receives the .msq bytes, library-owned: free with msq_free()
 *   out_size   receives their count
 *   result     caller-owned, filled when not NULL
 * Nothing is read from the caller's memory after the call. */
msq_status msq_encode(const msq_sequence_info* info, const float* positions, const uint32_t* faces, uint32_t face_count,
                      const msq_encode_options* options, uint8_t** out_data, size_t* out_size,
                      msq_encode_result* result);

/* ------------------------------------------------------------------------
 * Decoding */

/* A .msq file opened for decoding (opaque). */
typedef struct msq_decoder msq_decoder;

typedef struct msq_decode_options {
  uint32_t threads;      /* 0 one per core, 1 the calling thread alone, n at most n */
  uint32_t max_vertices; /* limits checked before anything is allocated */
  uint32_t max_frames;
  uint64_t max_gof_bytes; /* working memory of one GOF */
  /* Nonzero: msq_decoder_open copies the bytes (the caller may free them at
   * once); 0 (the default): the decoder reads the caller's bytes, which must
   * stay alive and unchanged until msq_decoder_close. */
  int copy_input;
} msq_decode_options;

/* The defaults: one thread per core, 2^26 vertices, 2^30 frames, 4 GiB per
 * GOF, no copy. */
void msq_decode_options_init(msq_decode_options* options);

/* A .msq file's header. */
typedef struct msq_header {
  uint32_t format_version;
  uint32_t frame_count;
  uint32_t vertex_count;
  uint32_t face_count;
  uint32_t gof_size;  /* frames per GOF; the last GOF may be shorter */
  uint32_t gof_count; /* GOF g holds frames [g gof_size, min((g + 1) gof_size, frame_count)) */
  uint32_t levels;
  uint32_t clusters;
  msq_profile profile;
  uint32_t compensation; /* 1 with geometry compensation */
  double frame_rate;     /* frames per second, 0 if unknown */
  double start_time;
  float bbox_diagonal; /* of the first frame */
} msq_header;

/* Opens the .msq held in data[0, size): reads the header, the faces and the
 * index; decodes no GOF.
 *   data     caller-owned; unless options->copy_input, it must stay alive
 *            and unchanged until msq_decoder_close
 *   options  caller-owned, read during the call; NULL: the defaults
 *   name     caller-owned, used in messages; NULL: "memory"
 *   out      receives the decoder, library-owned: msq_decoder_close()
 */
msq_status msq_decoder_open(const uint8_t* data, size_t size, const msq_decode_options* options, const char* name,
                            msq_decoder** out);

/* Frees the decoder and everything it handed out. NULL is ignored. */
void msq_decoder_close(msq_decoder* decoder);

/* Copies the header into caller-owned *out. */
msq_status msq_decoder_header(const msq_decoder* decoder, msq_header* out);

/* The triangles: *faces receives 3 x *face_count vertex indices (library-
 * owned, valid until msq_decoder_close; NULL when there is none), in the
 * coder's order, each keeping its orientation. */
msq_status msq_decoder_faces(const msq_decoder* decoder, const uint32_t** faces, uint32_t* face_count);

/* Decodes GOF `gof` < gof_count: *positions receives its frames, *frame_count
 * x vertex_count x 3 floats from frame *first_frame on (library-owned, valid
 * until the next msq_decoder_decode_gof or msq_decoder_read_frame on this
 * decoder or its close). Reading GOFs in order decodes each once. */
msq_status msq_decoder_decode_gof(msq_decoder* decoder, uint32_t gof, const float** positions, uint32_t* first_frame,
                                  uint32_t* frame_count);

/* Decodes frame `frame` < frame_count into caller-owned xyz, which holds
 * float_count floats: exactly vertex_count x 3. In order or at random (a
 * jump decodes what the frame's GOF depends on first). Invalidates what
 * msq_decoder_decode_gof returned last. */
msq_status msq_decoder_read_frame(msq_decoder* decoder, uint32_t frame, float* xyz, size_t float_count);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* MESHSEQ_MESHSEQ_C_H_ */
