// Raster images and the files previews are written as, one header per topic:
//   rgb_image.hpp  the Image type, blit, fillRect, resizeImage
//   png.hpp        PNG write (stb_image_write), reading any stb_image format
//   palette.hpp    colour quantisation (median cut, fixed cube)
//   lzw.hpp        GIF's LZW compression
//   gif.hpp        animated GIF
//   video.hpp      MP4 through an ffmpeg on PATH
// This header includes all of them, for code that writes several formats; include
// the topic header where one is enough.
#pragma once

#include "trj/io/gif.hpp"
#include "trj/io/lzw.hpp"
#include "trj/io/palette.hpp"
#include "trj/io/png.hpp"
#include "trj/io/rgb_image.hpp"
#include "trj/io/video.hpp"
