/* A .msq decoder linked to the decoder-only library: reads FILE, decodes
 * every frame in order, prints the header and a checksum of the frames.
 *
 *   decode_only FILE.msq
 */
#include <meshseq/meshseq_c.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char** argv) {
  FILE* f;
  long size;
  uint8_t* data;
  msq_decoder* decoder = NULL;
  msq_decode_options options;
  msq_header h;
  float* xyz;
  double sum = 0.0;
  uint32_t k, i;
  if (argc != 2) {
    fprintf(stderr, "usage: decode_only FILE.msq\n");
    return 2;
  }
  f = fopen(argv[1], "rb");
  if (!f || fseek(f, 0, SEEK_END) != 0 || (size = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
    fprintf(stderr, "decode_only: cannot read %s\n", argv[1]);
    return 1;
  }
  data = malloc(size > 0 ? (size_t)size : 1);
  if (!data || fread(data, 1, (size_t)size, f) != (size_t)size) return 1;
  fclose(f);
  msq_decode_options_init(&options);
  options.copy_input = 1; /* the bytes are freed at once */
  if (msq_decoder_open(data, (size_t)size, &options, argv[1], &decoder) != MSQ_OK) {
    fprintf(stderr, "decode_only: %s\n", msq_last_error());
    return 1;
  }
  free(data);
  msq_decoder_header(decoder, &h);
  xyz = malloc(sizeof(float) * 3 * h.vertex_count);
  if (!xyz) return 1;
  for (k = 0; k < h.frame_count; ++k) {
    if (msq_decoder_read_frame(decoder, k, xyz, 3 * (size_t)h.vertex_count) != MSQ_OK) {
      fprintf(stderr, "decode_only: %s\n", msq_last_error());
      return 1;
    }
    for (i = 0; i < 3 * h.vertex_count; ++i) sum += xyz[i];
  }
  printf(
      "decode_only: %s: format %u, %u frames x %u vertices, %u faces, %u GOFs of %u, %s profile, "
      "sum of coordinates %.6f\n",
      argv[1], h.format_version, h.frame_count, h.vertex_count, h.face_count, h.gof_count, h.gof_size,
      h.profile == MSQ_PROFILE_PAPER ? "paper" : "default", sum);
  free(xyz);
  msq_decoder_close(decoder);
  return 0;
}
