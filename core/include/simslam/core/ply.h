// PLY point clouds and triangle meshes (binary little-endian and ASCII;
// xyz with optional rgb, normal and faces).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace simslam {

struct PlyData {
  std::vector<Eigen::Vector3f> positions;
  std::vector<std::array<uint8_t, 3>> colors;  // empty or one per vertex
  std::vector<Eigen::Vector3f> normals;        // empty or one per vertex
  std::vector<Eigen::Vector3i> faces;          // empty for point clouds
  std::vector<std::string> comments;           // header comments (provenance)
};

enum class PlyEncoding { kBinaryLittleEndian, kAscii };

// Writes atomically. Throws InputError on I/O failure, CHECKs size mismatches.
void WritePly(const std::string& path, const PlyData& data,
              PlyEncoding encoding = PlyEncoding::kBinaryLittleEndian);
// Reads ASCII, binary little- and big-endian; float/double/uchar/int property
// types; vertex properties x y z [red green blue [alpha]] [nx ny nz] in any
// order; faces as polygon lists (triangulated as fans). Throws InputError
// "file: what is wrong" for truncated or malformed files.
PlyData ReadPly(const std::string& path);
// Walks the header and every record of a PLY file without keeping anything:
// the check before another reader (assimp) gets the file, which crashes,
// hangs or allocates gigabytes on truncated headers and counts the file
// cannot hold. Throws the same InputErrors as ReadPly.
void CheckPlyStructure(const std::string& path);

}  // namespace simslam
