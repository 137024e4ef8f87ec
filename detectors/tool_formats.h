#pragma once

// Readers of the per-camera files that two widely used 2D pose tools write,
// for the `precomputed` detector (detectors/precomputed.h; docs/recordings.md
// "Other tools' files"). Each reads one camera's file: its keypoint names, and
// per frame (ids = video frame indices from 0) the persons found.
//
// - SLEAP analysis HDF5 (`sleap-convert --format analysis`, or File > Export
//   Analysis HDF5 in SLEAP's GUI): datasets `tracks` (float, x/y in pixels, NaN
//   for a missing point), `node_names` (strings), `track_occupancy` (integer or
//   boolean) and `point_scores` (float, optional). SLEAP writes them transposed
//   for MATLAB by default, so that h5py reads tracks as (tracks, 2, nodes,
//   frames), track_occupancy as (frames, tracks) and point_scores as (tracks,
//   nodes, frames); files written without the transposition, tracks as (frames,
//   nodes, 2, tracks), are read too. A person is an occupied track with at least
//   one point.
// - DeepLabCut CSV and HDF5 (analyze_videos): a pandas DataFrame indexed by
//   frame, with MultiIndex columns (scorer, bodyparts, coords) or, for
//   multi-animal projects, (scorer, individuals, bodyparts, coords); coords run
//   x, y, likelihood. The CSV holds one header row per level; the HDF5 file is
//   pandas' "table" format (the key df_with_missing that DeepLabCut uses, or the
//   file's only key), whose column names PyTables stores as a protocol-0 pickle
//   (values_block_0_kind), read here by a small parser that accepts only the
//   opcodes of a list of string tuples. A person is an individual with at least
//   one point; DeepLabCut's "single" individual (unique bodyparts) is not a
//   person and is left out, with a note.
// Pixel coordinates are taken as written (both tools use the pixel-centre
// convention of OpenCV, as handbench does).

#include <string>
#include <vector>

#include "core/data.h"

namespace hb {

struct ToolCameraFile {
  std::vector<std::string> keypoints;  // names in file order
  std::vector<long long> ids;          // frame ids, ascending
  // Parallel to ids: the persons of each frame, each keypoints.size() points
  // (missing = NaN with confidence 0).
  std::vector<std::vector<std::vector<Detection2D>>> persons;
  std::vector<std::string> notes;
};

// A detection as read from a file, or missing (NaN, confidence 0) when its
// confidence is not positive or a coordinate is not finite: the rule of every
// `precomputed` reader.
Detection2D DetectionOrMissing(double u, double v, double confidence);

// Throws hb::Error naming the file and the dataset, row or column for a file
// that is not of the format, shapes that disagree, a score outside [0, 1]
// (SLEAP: scores above 1 are clipped to 1 when `clip_scores`).
ToolCameraFile ReadSleapAnalysisFile(const std::string& path, bool clip_scores);
ToolCameraFile ReadDlcCsvFile(const std::string& path);
ToolCameraFile ReadDlcH5File(const std::string& path);

// The strings of a pickle (protocol 0) of a list of tuples of strings, as
// PyTables stores pandas' column names; exposed for tests. Throws on anything
// else, naming `where`.
std::vector<std::vector<std::string>> ParseProtocol0StringTuples(const std::string& pickle,
                                                                 const std::string& where);

}  // namespace hb
