/* The C API from C: encodes a generated animation, decodes it GOF by GOF,
 * checks that the decoded frames' largest error is exactly the one the
 * encoder reported, that damaged bytes give an error and a message, and
 * writes the file to OUTPUT (for decode_only).
 *
 *   roundtrip_c OUTPUT.msq
 */
#include <math.h>
#include <meshseq/meshseq_c.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { NX = 20, NY = 12, FRAMES = 50, V = NX * NY };

static int fail(const char* what) {
  fprintf(stderr, "roundtrip_c: %s: %s\n", what, msq_last_error());
  return 1;
}

int main(int argc, char** argv) {
  float* positions = malloc(sizeof(float) * 3 * V * FRAMES);
  uint32_t* faces = malloc(sizeof(uint32_t) * 6 * (NX - 1) * (NY - 1));
  uint32_t face_count = 0;
  msq_sequence_info info = {FRAMES, V, 25.0, 0.0};
  msq_encode_options options;
  msq_encode_result result;
  uint8_t* data = NULL;
  size_t size = 0;
  msq_decoder* decoder = NULL;
  msq_header header;
  double max_error = 0.0;
  uint32_t g, t, i, j;
  if (argc != 2) {
    fprintf(stderr, "usage: roundtrip_c OUTPUT.msq\n");
    return 2;
  }
  if (!positions || !faces) return 1;
  for (j = 0; j + 1 < NY; ++j) {
    for (i = 0; i + 1 < NX; ++i) {
      const uint32_t a = j * NX + i, b = a + 1, c = a + NX, d = c + 1;
      const uint32_t tri[6] = {a, b, d, a, d, c};
      memcpy(faces + 3 * face_count, tri, sizeof tri);
      face_count += 2;
    }
  }
  for (t = 0; t < FRAMES; ++t) {
    for (i = 0; i < V; ++i) {
      const float x = (float)(i % NX) / (NX - 1), y = (float)(i / NX) / (NY - 1);
      float* p = positions + 3 * ((size_t)t * V + i);
      p[0] = x;
      p[1] = y + 0.05f * sinf(3.0f * x + 0.1f * (float)t);
      p[2] = 0.2f * x * cosf(4.0f * y - 0.15f * (float)t);
    }
  }

  msq_encode_options_init(&options);
  options.target_bpvf = 8.0;
  if (msq_encode(&info, positions, faces, face_count, &options, &data, &size, &result) != MSQ_OK) {
    return fail("msq_encode");
  }
  if (msq_decoder_open(data, size, NULL, "roundtrip_c.msq", &decoder) != MSQ_OK) return fail("msq_decoder_open");
  if (msq_decoder_header(decoder, &header) != MSQ_OK) return fail("msq_decoder_header");
  for (g = 0; g < header.gof_count; ++g) {
    const float* frames = NULL;
    uint32_t first = 0, count = 0;
    size_t k;
    if (msq_decoder_decode_gof(decoder, g, &frames, &first, &count) != MSQ_OK) return fail("msq_decoder_decode_gof");
    for (k = 0; k < (size_t)count * V * 3; ++k) {
      const double e = fabs((double)positions[(size_t)first * V * 3 + k] - (double)frames[k]);
      if (e > max_error) max_error = e;
    }
  }
  msq_decoder_close(decoder);
  if (max_error != result.max_abs_error) {
    fprintf(stderr, "roundtrip_c: decoded error %g, the encoder reported %g\n", max_error, result.max_abs_error);
    return 1;
  }
  /* Half a file: an error and a message, the output pointer untouched. */
  decoder = NULL;
  if (msq_decoder_open(data, size / 2, NULL, "half.msq", &decoder) == MSQ_OK || decoder != NULL ||
      msq_last_error()[0] == '\0') {
    fprintf(stderr, "roundtrip_c: half a file opened\n");
    return 1;
  }
  printf(
      "roundtrip_c: meshseq %s: %u frames x %u vertices -> %lu bytes (%.3f bpvf, KG %.4f %%); "
      "half a file: %s\n",
      msq_version(), header.frame_count, header.vertex_count, (unsigned long)size, result.bpvf, result.kg_error_percent,
      msq_last_error());
  {
    FILE* f = fopen(argv[1], "wb");
    if (!f || fwrite(data, 1, size, f) != size || fclose(f) != 0) {
      fprintf(stderr, "roundtrip_c: cannot write %s\n", argv[1]);
      return 1;
    }
  }
  msq_free(data);
  free(positions);
  free(faces);
  return 0;
}
