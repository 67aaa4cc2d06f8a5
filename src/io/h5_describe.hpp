// What the datasets of revreplay's HDF5 files mean, written into the files themselves
// (docs/cli.md, trace.h5 and activity/exp_<k>.h5): every dataset carries the attributes
// "description", "units" (one per column, "" for none) and, where they apply, "columns" (the
// column names, those of the CSV it replaces), "rows" (what a row is) and "codes" (the meaning
// of each value of a coded dataset: the phase column, the event names). The place cells' field
// centres: activity files have the dataset /cells [N, 2] (x, y in m); trace.h5 (whose datasets
// stay those of the CSVs) the root attributes cell_x and cell_y [N]; both "cell_order" (cell =
// row * n + col, row 0 north; N = n^2 = place.grid_n^2, 100 by default) and the root attributes
// n_place and n_action (the network's size). Numbers are written as before; only attributes are new.
#pragma once

#include <string>
#include <vector>

#include "io/hdf5.hpp"
#include "model/params.hpp"

namespace revreplay::io {

// trace.h5 (revreplay trace --format hdf5): the attributes of every dataset, including the
// snapshots weights_t<token>, elig_t<token>, and the cells' centres. Call once every dataset is written.
void describe_trace_h5(H5File& f, const model::Params& p, const std::vector<std::string>& snapshot_tokens);
// activity/exp_<k>.h5 (revreplay run --record-activity --format hdf5): the attributes of every
// dataset (its /cells is written by the runner), and the root's n_place and n_action.
void describe_activity_h5(H5File& f, const model::Params& p);

}  // namespace revreplay::io
