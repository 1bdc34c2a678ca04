/* fuzz_tiff: the TIFF reader (camera/tiff.c through libtiff): every page's
 * directory at open, then pages' pixels; see fuzz_reader.h. */
#include "fuzz_reader.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    return fuzz_reader_one(&bk_rec_tiff, data, size);
}
