/* Rewrites an 8-bit RGB(A) PNG as a 216-colour palette PNG (6 levels per channel, nearest level,
 * no dithering), at the highest zlib level. Used once to shrink the TUM fr1_rpy colour frames
 * carried in tests/data (their colours only tint points; depth frames are carried unchanged).
 * Build: cc -O2 -o posterise_png posterise_png.c -lpng    Run: posterise_png IN.png OUT.png */
#include <png.h>
#include <stdio.h>
#include <stdlib.h>

int main(int argc, char** argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: %s IN.png OUT.png\n", argv[0]);
    return 2;
  }
  png_image in = {0};
  in.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&in, argv[1])) {
    fprintf(stderr, "%s: %s\n", argv[1], in.message);
    return 1;
  }
  in.format = PNG_FORMAT_RGB;
  png_bytep rgb = malloc(PNG_IMAGE_SIZE(in));
  if (!rgb || !png_image_finish_read(&in, NULL, rgb, 0, NULL)) {
    fprintf(stderr, "%s: %s\n", argv[1], in.message);
    return 1;
  }
  const unsigned w = in.width, h = in.height;
  png_bytep idx = malloc((size_t)w * h);
  for (size_t i = 0; i < (size_t)w * h; ++i) {
    int l[3];
    for (int c = 0; c < 3; ++c) l[c] = (rgb[3 * i + c] * 5 + 127) / 255;
    idx[i] = (png_byte)(l[0] * 36 + l[1] * 6 + l[2]);
  }
  FILE* f = fopen(argv[2], "wb");
  if (!f) {
    perror(argv[2]);
    return 1;
  }
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) return 1;
  png_init_io(png, f);
  png_set_compression_level(png, 9);
  png_set_IHDR(png, info, w, h, 8, PNG_COLOR_TYPE_PALETTE, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_color pal[216];
  for (int i = 0; i < 216; ++i) {
    pal[i].red = (png_byte)(i / 36 * 51);
    pal[i].green = (png_byte)(i / 6 % 6 * 51);
    pal[i].blue = (png_byte)(i % 6 * 51);
  }
  png_set_PLTE(png, info, pal, 216);
  png_write_info(png, info);
  for (unsigned v = 0; v < h; ++v) png_write_row(png, idx + (size_t)v * w);
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  fclose(f);
  free(rgb);
  free(idx);
  return 0;
}
