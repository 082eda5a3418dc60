#include "drivers/pixel/pixel_format.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <vector>

namespace edgecarve {
namespace {

std::vector<std::uint8_t> Ramp(int w, int h) {
  std::vector<std::uint8_t> v(static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) v[y * w + x] = static_cast<std::uint8_t>((x * 7 + y * 13) & 0xFF);
  return v;
}

TEST(PixelFormatTest, NamesRoundTrip) {
  for (PixelFormat f :
       {PixelFormat::kGrey8, PixelFormat::kYuyv, PixelFormat::kBayerRggb8, PixelFormat::kBayerBggr8,
        PixelFormat::kBayerGrbg8, PixelFormat::kBayerGbrg8, PixelFormat::kMjpeg}) {
    EXPECT_EQ(ParsePixelFormat(ToString(f)), f);
  }
  EXPECT_EQ(ParsePixelFormat("mono8"), PixelFormat::kGrey8);
  EXPECT_FALSE(ParsePixelFormat("rgb24").has_value());
}

TEST(PixelFormatTest, Grey8CopiesAndHonoursStride) {
  const int w = 10, h = 4, stride = 16;
  std::vector<std::uint8_t> padded(stride * h, 0xEE);
  const auto ramp = Ramp(w, h);
  for (int y = 0; y < h; ++y) std::copy_n(&ramp[y * w], w, &padded[y * stride]);
  GrayImage out;
  ASSERT_EQ(ConvertToGray(PixelFormat::kGrey8, padded.data(), padded.size(), w, h, stride, &out),
            "");
  EXPECT_EQ(out.pixels, ramp);
  // A buffer holding only the pixels of the last row is still complete.
  ASSERT_EQ(
      ConvertToGray(PixelFormat::kGrey8, padded.data(), stride * (h - 1) + w, w, h, stride, &out),
      "");
  EXPECT_EQ(out.pixels, ramp);
}

TEST(PixelFormatTest, YuyvTakesLuma) {
  const int w = 6, h = 3;
  const auto luma = Ramp(w, h);
  std::vector<std::uint8_t> yuyv(w * h * 2);
  for (int i = 0; i < w * h; ++i) {
    yuyv[2 * i] = luma[i];
    yuyv[2 * i + 1] = static_cast<std::uint8_t>(i % 2 ? 0x10 : 0xF0);  // chroma must be ignored
  }
  GrayImage out;
  ASSERT_EQ(ConvertToGray(PixelFormat::kYuyv, yuyv.data(), yuyv.size(), w, h, 0, &out), "");
  EXPECT_EQ(out.pixels, luma);
  EXPECT_NE(ConvertToGray(PixelFormat::kYuyv, yuyv.data(), 10, 5, 1, 0, &out), "");  // odd width
}

TEST(PixelFormatTest, WrongSizeRejectedWithClearMessage) {
  std::vector<std::uint8_t> buf(100);
  GrayImage out;
  const std::string msg = ConvertToGray(PixelFormat::kYuyv, buf.data(), buf.size(), 8, 8, 0, &out);
  EXPECT_NE(msg.find("wrong-size yuyv frame: 8x8 needs 128 bytes, got 100"), std::string::npos)
      << msg;
  std::vector<std::uint8_t> big(200);
  EXPECT_NE(ConvertToGray(PixelFormat::kGrey8, big.data(), big.size(), 8, 8, 0, &out), "");
  EXPECT_NE(ConvertToGray(PixelFormat::kGrey8, big.data(), big.size(), 8, 8, 4, &out), "");
  EXPECT_NE(ConvertToGray(PixelFormat::kGrey8, nullptr, 0, 8, 8, 0, &out), "");
  EXPECT_EQ(ExpectedFrameBytes(PixelFormat::kMjpeg, 8, 8), 0u);
}

// Mosaics a uniform colour with the given 2x2 pattern ('R','G','B' row-major).
std::vector<std::uint8_t> Mosaic(const char* pattern, int w, int h, int r, int g, int b) {
  std::vector<std::uint8_t> v(w * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const char c = pattern[(y % 2) * 2 + (x % 2)];
      v[y * w + x] = static_cast<std::uint8_t>(c == 'R' ? r : c == 'G' ? g : b);
    }
  return v;
}

TEST(PixelFormatTest, BayerPatternsDemosaicToLuminance) {
  // Red and blue weigh differently in luminance, so a swapped pattern shows.
  const int r = 200, g = 100, b = 20, w = 16, h = 12;
  const double expected = 0.299 * r + 0.587 * g + 0.114 * b;
  const std::pair<PixelFormat, const char*> cases[] = {{PixelFormat::kBayerRggb8, "RGGB"},
                                                       {PixelFormat::kBayerBggr8, "BGGR"},
                                                       {PixelFormat::kBayerGrbg8, "GRBG"},
                                                       {PixelFormat::kBayerGbrg8, "GBRG"}};
  for (const auto& [format, pattern] : cases) {
    const auto raw = Mosaic(pattern, w, h, r, g, b);
    GrayImage out;
    ASSERT_EQ(ConvertToGray(format, raw.data(), raw.size(), w, h, 0, &out), "");
    // Interior pixels (borders are interpolated from fewer neighbours).
    for (int y = 2; y < h - 2; ++y)
      for (int x = 2; x < w - 2; ++x)
        ASSERT_NEAR(out.at(x, y), expected, 2.0) << pattern << " at " << x << "," << y;
  }
}

std::vector<std::uint8_t> EncodeJpeg(const std::vector<std::uint8_t>& grey, int w, int h) {
  const cv::Mat img(h, w, CV_8UC1, const_cast<std::uint8_t*>(grey.data()));
  std::vector<std::uint8_t> jpeg;
  EXPECT_TRUE(cv::imencode(".jpg", img, jpeg, {cv::IMWRITE_JPEG_QUALITY, 95}));
  return jpeg;
}

TEST(PixelFormatTest, MjpegDecodes) {
  const int w = 32, h = 24;
  std::vector<std::uint8_t> grey(w * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) grey[y * w + x] = static_cast<std::uint8_t>(x * 8);
  auto jpeg = EncodeJpeg(grey, w, h);
  jpeg.resize(jpeg.size() + 37, 0);  // drivers hand over zero-padded buffers
  GrayImage out;
  ASSERT_EQ(ConvertToGray(PixelFormat::kMjpeg, jpeg.data(), jpeg.size(), w, h, 0, &out), "");
  double max_err = 0;
  for (int i = 0; i < w * h; ++i)
    max_err = std::max(max_err, std::abs(out.pixels[i] - 1.0 * grey[i]));
  EXPECT_LT(max_err, 6.0);
  // Decoded size differing from the configured one is an error.
  EXPECT_NE(ConvertToGray(PixelFormat::kMjpeg, jpeg.data(), jpeg.size(), 64, 48, 0, &out)
                .find("wrong-size mjpeg"),
            std::string::npos);
}

TEST(PixelFormatTest, CorruptMjpegIsAnErrorNotACrash) {
  const int w = 32, h = 24;
  std::vector<std::uint8_t> grey(w * h, 77);
  const auto jpeg = EncodeJpeg(grey, w, h);
  GrayImage out;
  auto truncated = std::vector<std::uint8_t>(jpeg.begin(), jpeg.begin() + jpeg.size() / 2);
  EXPECT_NE(ConvertToGray(PixelFormat::kMjpeg, truncated.data(), truncated.size(), w, h, 0, &out)
                .find("truncated"),
            std::string::npos);
  std::vector<std::uint8_t> noise(500);
  for (std::size_t i = 0; i < noise.size(); ++i) noise[i] = static_cast<std::uint8_t>(i * 31 + 7);
  EXPECT_NE(ConvertToGray(PixelFormat::kMjpeg, noise.data(), noise.size(), w, h, 0, &out), "");
  // Markers intact but the header destroyed: the decoder itself must fail.
  auto garbled = jpeg;
  for (std::size_t i = 2; i + 2 < garbled.size(); ++i) garbled[i] = 0x5A;
  EXPECT_NE(ConvertToGray(PixelFormat::kMjpeg, garbled.data(), garbled.size(), w, h, 0, &out), "");
}

}  // namespace
}  // namespace edgecarve

namespace edgecarve {
namespace {

// USB cameras send MJPEG frames without Huffman tables (DHT), relying on
// the standard ones; the decoder must cope.
TEST(PixelFormatTest, MjpegWithoutHuffmanTables) {
  const int w = 32, h = 16;
  std::vector<std::uint8_t> grey(w * h);
  for (int i = 0; i < w * h; ++i) grey[i] = static_cast<std::uint8_t>((i * 5) & 0xFF);
  const cv::Mat img(h, w, CV_8UC1, grey.data());
  std::vector<std::uint8_t> jpeg;
  // Standard tables only (no optimisation), as camera encoders use.
  ASSERT_TRUE(cv::imencode(".jpg", img, jpeg,
                           {cv::IMWRITE_JPEG_QUALITY, 95, cv::IMWRITE_JPEG_OPTIMIZE, 0}));
  std::vector<std::uint8_t> stripped = {0xFF, 0xD8};
  std::size_t i = 2;
  int removed = 0;
  while (i + 4 <= jpeg.size()) {
    ASSERT_EQ(jpeg[i], 0xFF);
    const std::uint8_t marker = jpeg[i + 1];
    const std::size_t len = (jpeg[i + 2] << 8) | jpeg[i + 3];
    if (marker == 0xDA) {  // start of scan: the rest is entropy-coded data
      stripped.insert(stripped.end(), jpeg.begin() + static_cast<long>(i), jpeg.end());
      break;
    }
    if (marker == 0xC4) {
      ++removed;
    } else {
      stripped.insert(stripped.end(), jpeg.begin() + static_cast<long>(i),
                      jpeg.begin() + static_cast<long>(i + 2 + len));
    }
    i += 2 + len;
  }
  ASSERT_GT(removed, 0);
  GrayImage a, b;
  ASSERT_EQ(ConvertToGray(PixelFormat::kMjpeg, jpeg.data(), jpeg.size(), w, h, 0, &a), "");
  ASSERT_EQ(ConvertToGray(PixelFormat::kMjpeg, stripped.data(), stripped.size(), w, h, 0, &b), "");
  EXPECT_EQ(a.pixels, b.pixels);
}

}  // namespace
}  // namespace edgecarve
