// Malformed and truncated input must give an InputError that says where and
// what, never a crash or a huge allocation.
#include <gtest/gtest.h>

#include <sstream>

#include "core/common/error.h"
#include "core/mesh/ply.h"

namespace edgecarve {
namespace {

// The message of the InputError that reading `bytes` throws, or "" if none.
std::string ReadError(const std::string& bytes) {
  std::istringstream in(bytes);
  try {
    ReadPly(in, "bad.ply");
  } catch (const InputError& error) {
    return error.what();
  }
  return "";
}

std::string ValidBinary() {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.triangles = {{0, 1, 2}};
  return EncodePly(mesh, {});
}

const std::string kAsciiHead =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";

TEST(PlyMalformed, EveryTruncationOfABinaryFileIsAnInputError) {
  const std::string bytes = ValidBinary();
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    const std::string message = ReadError(bytes.substr(0, n));
    EXPECT_NE(message, "") << "prefix of " << n << " bytes was accepted";
    EXPECT_EQ(message.rfind("bad.ply", 0), 0U) << message;
  }
  EXPECT_EQ(ReadError(bytes), "");
}

TEST(PlyMalformed, HeaderErrorsNameTheLine) {
  EXPECT_EQ(ReadError("plx\n"), "bad.ply:1: not a PLY file (first line is not 'ply')");
  EXPECT_EQ(ReadError("ply\nformat binary_middle_endian 1.0\nend_header\n"),
            "bad.ply:2: unsupported format 'binary_middle_endian'");
  EXPECT_EQ(ReadError("ply\nformat ascii 1.0\nelement vertex 1\nproperty quaternion x\n"
                      "end_header\n"),
            "bad.ply:4: unknown type in 'property quaternion x'");
  EXPECT_EQ(ReadError("ply\nformat ascii 1.0\nproperty float x\nend_header\n"),
            "bad.ply:3: property before any element");
  EXPECT_EQ(ReadError("ply\nformat ascii 1.0\nelement vertex -5\nend_header\n"),
            "bad.ply:3: malformed element line 'element vertex -5'");
  EXPECT_EQ(ReadError("ply\nelement vertex 0\nend_header\n"), "bad.ply: header has no format line");
  EXPECT_EQ(ReadError("ply\nformat ascii 1.0\ncomment edgecarve time_ns soon\nend_header\n"),
            "bad.ply:3: malformed metadata comment 'edgecarve time_ns soon'");
  EXPECT_EQ(ReadError("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                      "property float y\nend_header\n0 0\n"),
            "bad.ply:3: vertex element has no scalar property z");
  EXPECT_EQ(ReadError("ply\nformat ascii 1.0\nelement vertex 0\n"),
            "bad.ply:4: truncated header (no end_header)");
}

TEST(PlyMalformed, HugeDeclaredCountsFailBeforeAllocating) {
  const std::string message = ReadError(
      "ply\nformat binary_little_endian 1.0\nelement vertex 18446744073709551615\n"
      "property float x\nproperty float y\nproperty float z\nend_header\n\1\2\3\4");
  EXPECT_NE(message.find("declares 18446744073709551615 vertices"), std::string::npos) << message;

  std::string bytes = ValidBinary();
  // The face's list length byte (the last 13 bytes are one face): 3 -> 250.
  bytes[bytes.size() - 13] = static_cast<char>(250);
  const std::string list_message = ReadError(bytes);
  EXPECT_NE(list_message.find("list of 250 values exceeds the remaining data"), std::string::npos)
      << list_message;

  EXPECT_NE(ReadError("ply\nformat ascii 1.0\nelement face 4000000000\n"
                      "property list uchar int vertex_indices\nend_header\n3 0 1 2\n")
                .find("declares 4000000000 faces"),
            std::string::npos);
}

TEST(PlyMalformed, AsciiBodyErrorsNameTheLine) {
  EXPECT_EQ(ReadError(kAsciiHead + "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"),
            "bad.ply: triangle 0 references vertex 7 of 3");
  EXPECT_EQ(ReadError(kAsciiHead + "0 0 0\n1 0 zero\n0 1 0\n3 0 1 2\n"),
            "bad.ply:11: malformed number 'zero'");
  EXPECT_EQ(ReadError(kAsciiHead + "0 0 0\n1 0\n0 1 0\n3 0 1 2\n"),
            "bad.ply:11: too few values on the line");
  EXPECT_EQ(ReadError(kAsciiHead + "0 0 0\n1 0 0 5\n0 1 0\n3 0 1 2\n"),
            "bad.ply:11: extra values on the line");
  EXPECT_EQ(ReadError(kAsciiHead + "0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"),
            "bad.ply:13: face 0 has invalid vertex index -1");
  EXPECT_EQ(ReadError(kAsciiHead + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n"),
            "bad.ply:13: face 0 has fewer than 3 vertices");
  EXPECT_EQ(ReadError(kAsciiHead + "0 0 0\n1 0 0\n0 1 0\n9 0 1 2\n"),
            "bad.ply:13: list of 9 values exceeds the remaining data");
  EXPECT_EQ(ReadError(kAsciiHead + "0 0 0\n1 0 0\n"),
            "bad.ply:12: file ends before all elements were read");
  EXPECT_EQ(ReadError(kAsciiHead + "0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n"),
            "bad.ply:11: vertex 1 is not finite");
  EXPECT_EQ(ReadError(kAsciiHead + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"), "");
}

TEST(PlyMalformed, FaceWithoutIndexListIsRejected) {
  EXPECT_NE(
      ReadError("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                "property float z\nelement face 1\nproperty list uchar int corners\n"
                "end_header\n3 0 1 2\n")
          .find("face element has no vertex_indices list"),
      std::string::npos);
}

TEST(PlyMalformed, RandomByteFlipsNeverCrash) {
  const std::string bytes = ValidBinary();
  std::uint32_t state = 12345;
  int errors = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::string mutated = bytes;
    for (int k = 0; k < 3; ++k) {
      state = state * 1664525U + 1013904223U;
      mutated[state % mutated.size()] = static_cast<char>(state >> 24);
    }
    errors += ReadError(mutated).empty() ? 0 : 1;
  }
  // Most flips land in float payload (harmless); some must be caught.
  EXPECT_GT(errors, 0);
}

}  // namespace
}  // namespace edgecarve
