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
                  {"filter", g.secondsFilter}, {"write", r.secondsWrite},         {"total", r.secondsTotal}};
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
  j["grid"] = {{"needed", r.voxelSize > 0}, {"band_width", r.bandWidth}, {"active_voxels", r.gridVoxels},
               {"bytes", r.gridBytes}};
  j["octree"] = {{"depth", g.octreeDepth},
                 {"balance_splits", g.balanceSplits},
                 {"unresolved_leaves", g.unresolvedLeaves},
                 {"one_sample_guaranteed", g.unresolvedLeaves == 0}};
  j["filter"] = {{"candidates_generated", g.candidatesGenerated},
                 {"candidates_per_point", r.points ? double(g.candidates) / double(r.points) : 0.0},
                 {"tiles", g.tiles},
                 {"tile_level", g.tileLevel},
                 {"max_spacing", g.maxSpacing}};
  return j.dump(2) + "\n";
}

}  // namespace wellspaced
