/* fuzz_video: the video reader (camera/video.c over FFmpeg's libraries,
 * loaded with dlopen): the packet scan at open, then decoding. FFmpeg itself
 * is not instrumented; what is fuzzed is buckle's handling of what it returns
 * (stream and codec checks, timestamps, geometry, pixel conversion, seeking);
 * see fuzz_reader.h. */
#include "fuzz_reader.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    return fuzz_reader_one(&bk_rec_video, data, size);
}
