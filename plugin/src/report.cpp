#include <nlohmann/json.hpp>

#include "wellspaced/wellspaced.h"

namespace wellspaced {

std::string reportToJson(const Report& r) {
  const PointGenerationStats& g = r.generation;
  nlohmann::ordered_json j;
  j["points"] = r.points;
  j["lipschitz"] = r.lipschitz;
  j["lipschitz_method"] = r.lipschitzMethod;
  j["beta"] = r.beta;
  j["scale"] = r.scale;
  j["delta"] = r.delta;
  j["voxel_size"] = r.voxelSize;
  j["octree_leaves"] = g.octreeLeaves;
  j["candidates"] = g.candidates;
  j["seconds"] = {{"grid", r.secondsGrid},     {"lipschitz", r.secondsLipschitz}, {"octree", g.secondsOctree},
                  {"boundary", r.boundary.seconds}, {"filter", g.secondsFilter},  {"write", r.secondsWrite},
                  {"total", r.secondsTotal}};
  j["seed"] = r.seed;
  j["threads"] = r.threads;
  j["formula"] = r.formula;
  j["plummer"] = nlohmann::ordered_json::array();
  for (const PlummerTermReport& p : r.plummer)
    j["plummer"].push_back({{"path", p.path},
                            {"reach", p.reach},
                            {"radius_beta", p.radiusBeta},
                            {"slope_at_reach", p.slopeAtReach},
                            {"action", p.action},
                            {"summary", p.summary}});
  const BoundaryReport& b = r.boundary;
  nlohmann::ordered_json boundary = {{"conform", b.conform}};
  if (!b.conform) boundary["skipped"] = b.skipped;
  boundary["ratio"] = b.ratio;
  boundary["points_by_dimension"] = {{"corner", b.pointsByDimension[0]},
                                     {"crease", b.pointsByDimension[1]},
                                     {"surface", b.pointsByDimension[2]},
                                     {"interior", b.pointsByDimension[3]}};
  boundary["crease_curves"] = b.creaseCurves;
  boundary["crease_candidates"] = b.creaseCandidates;
  boundary["surface_candidates"] = b.surfaceCandidates;
  boundary["surface_cells_unresolved"] = b.surfaceCellsUnresolved;
  boundary["seconds"] = b.seconds;
  boundary["alongside_grid"] = b.alongsideGrid;
  boundary["surfaces"] = nlohmann::ordered_json::array();
  for (const SurfaceEntry& s : b.surfaces)
    boundary["surfaces"].push_back({{"index", s.index}, {"primitive", s.primitive}, {"face", s.face}, {"path", s.path}});
  j["boundary"] = boundary;
  j["radius_edge_bound"] = r.radiusEdgeBound;
  j["feature_size"] = {{"used", r.usesFeatureSize}, {"note", r.featureSizeNote}};
  j["grid"] = {{"needed", r.voxelSize > 0},
               {"band_width", r.bandWidth},
               {"exterior_band_width", r.exteriorBandWidth},
               {"method", r.gridMethod},
               {"active_voxels", r.gridVoxels},
               {"bytes", r.gridBytes}};
  j["octree"] = {{"depth", g.octreeDepth},
                 {"balance_splits", g.balanceSplits},
                 {"unresolved_leaves", g.unresolvedLeaves},
                 {"one_sample_guaranteed", g.unresolvedLeaves == 0}};
  j["filter"] = {{"candidates_generated", g.candidatesGenerated},
                 {"candidates_per_point", r.points ? double(g.candidates) / double(r.points) : 0.0},
                 {"tiles", g.tiles},
                 {"lattice_tiles", g.latticeTiles},
                 {"lattice_candidates", g.latticeCandidates},
                 {"gap_filling", gapFillingName(r.gapFilling)},
                 {"gap_seeds", g.gapSeeds},
                 // Thread seconds summed over the workers: drawing and ordering the candidates,
                 // loading the neighbours' seeds, the greedy selection, the gap filling.
                 {"cpu_seconds", {{"candidates", g.cpuSecondsCandidates},
                                  {"halo", g.cpuSecondsHalo},
                                  {"select", g.cpuSecondsSelect},
                                  {"gaps", g.cpuSecondsGaps}}},
                 {"tile_level", g.tileLevel},
                 {"max_spacing", g.maxSpacing}};
  return j.dump(2) + "\n";
}

}  // namespace wellspaced
