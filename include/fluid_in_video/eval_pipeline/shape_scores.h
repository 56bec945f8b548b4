// A reconstructed closed mesh against the true one, per true object: volume, distances both
// ways over area-uniform surface samples (p95, Hausdorff), completeness. Objects are groups of
// the truth's closed components less than object_gap apart, transitively: the synthetic
// walker's six parts (gaps up to 3 cm) are one object, the crate and the ball (7 cm or more
// apart) two.
#pragma once

#include "fluid_in_video/common/mesh.h"

#include <cmath>
#include <string>
#include <vector>

namespace fiv {
namespace eval_pipeline {

struct ShapeParams {
  double sample_spacing = 0.01;           // m between surface samples (surface_samples.h)
  double max_samples = 200000;            // on the result: a larger surface is sampled more coarsely
  float voxel_size = 0.005f;              // m: the truth's level sets and volume lattice (solid_union.h)
  double completeness_tolerance = 0.05;   // share of the object's size: a true surface point within it of the mesh is covered
  float split_spacing = 0.01f;            // m: lattice that shares the result's volume among several objects
                                          // (coarser for a result over 0.64 m: 64 cells along its longest side)
  double object_gap = 0.05;               // m: true parts nearer than this (surface to surface) are one object
  std::string validate() const;           // empty, or the reason
};

struct ObjectShape {
  double size = 0;                 // m: largest extent of the object's true bounding box
  double truth_volume = 0;         // m^3: the union of its parts
  double mesh_volume = 0;          // m^3: the result's signed volume times the share of its inside nearest
                                   // this object's true surface (one object: all of it); NaN when the result is
                                   // not watertight or its inside cannot be found
  double p95_mesh_to_truth = 0;    // m, area-weighted over the result's samples nearest this object (NaN: none)
  double max_mesh_to_truth = 0;    // m (one-sided Hausdorff over the samples)
  double p95_truth_to_mesh = 0;    // m, over the object's outer true surface
  double max_truth_to_mesh = 0;    // m
  double completeness = 0;         // share of the outer true surface within completeness_tolerance*size of the result
  double volumeError() const { return truth_volume > 0 ? mesh_volume / truth_volume - 1.0 : std::nan(""); }
};

struct ShapeScore {
  std::string error;               // why nothing could be scored (invalid params, open truth); empty otherwise
  bool result_watertight = false;  // analyzeTopology(result).watertight()
  double mesh_volume = 0;          // m^3, signedVolume of the whole result
  double truth_volume = 0;         // m^3, the union of every true part
  std::vector<ObjectShape> objects;
};

// An empty result scores zero volume, infinite truth->mesh distances and completeness 0 on
// every object. True surface samples inside another part of the same object (walker joints) are
// not on the object's outer surface and are skipped.
ShapeScore scoreShape(const Mesh& result, const Mesh& truth, const ShapeParams& params = ShapeParams());

}  // namespace eval_pipeline
}  // namespace fiv
