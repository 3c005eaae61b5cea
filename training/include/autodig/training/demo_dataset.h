// Demonstration episodes on disk: one HDF5 file per episode in ACT's layout (demo.h), named
// episode_NNNNNN.hdf5 in a dataset folder.
//
// Thread safety: libhdf5 (the serial build) is not thread-safe; these functions serialize
// themselves on one process-wide mutex, so they may be called from several threads.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "autodig/training/demo.h"

namespace autodig::training {

// Writes `episode` to `path` atomically (`path`.tmp.<pid>, flushed and fsync'ed, then renamed):
// a reader never sees a partial file, and a failed write leaves an earlier file intact. Writes
// what ACT's reference loader reads (demo.h): the images, qpos, qvel (DemoQvel) and action
// datasets and the `sim` attribute, besides our own attributes. The file is in the HDF5 1.10
// format (checksummed metadata) and every dataset carries Fletcher-32 checksums, so that damage
// is found on reading; images are stored gzip-compressed in one chunk per frame (transparent to
// h5py and to ReadDemo).
// Throws std::invalid_argument naming the field when the episode is inconsistent (sizes that
// do not match steps x shape, non-finite values, actions outside [-1, 1], no steps) and
// std::runtime_error naming the path when the file cannot be written.
void WriteDemo(const std::string& path, const DemoEpisode& episode);

// Reads and validates one episode: the schema attribute (kDemoSchema), the camera attribute and
// its image dataset (uint8 [T, H, W, 3]), /observations/qpos (float [T, 11]) and /action (float
// [T, 4]) with one T > 0, finite values, actions within [-1, 1], control_period_s > 0 and the
// metadata attributes; /observations/qvel (float [T, 4], equal to qpos's kDemoQvelColumns) and
// the `sim` attribute (boolean) when present (files written before they existed lack them and
// read as sim = true). Throws std::runtime_error "<path>: <dataset or attribute>: expected ...,
// got ..." on the first problem; a truncated or damaged file (a failed checksum, a short file)
// is such an error too, with libhdf5's finding appended as "(HDF5: ...)".
DemoEpisode ReadDemo(const std::string& path);
// Same from the bytes of an episode file (libhdf5's core driver on a copy; no file is touched),
// with the same checks and errors; `name` stands for the file in them.
DemoEpisode ReadDemoFromMemory(std::string_view bytes, const std::string& name);

// The /observations/qvel rows of `episode`: steps x kDemoQvelDim, qpos's kDemoQvelColumns.
std::vector<float> DemoQvel(const DemoEpisode& episode);

// File name of episode `index` (0-based): "episode_000042.hdf5".
std::string DemoFileName(int index);
// Index of a name of that form, or -1 for any other name (temp files included).
int DemoIndexOf(const std::string& file_name);

// The episode files in `dir` (exactly episode_NNNNNN.hdf5, temp files and everything else
// ignored), full paths in index order. Throws std::runtime_error when `dir` is not a folder.
std::vector<std::string> ListDemos(const std::string& dir);

}  // namespace autodig::training
