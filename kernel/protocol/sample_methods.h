// The ways of bringing spheres into a cylindrical packing (SampleOptions::method). Each adds the
// walls (SampleWalls' order) and the spheres to an empty engine and leaves them at rest; the
// preparation (sample_preparation.h) then servo-consolidates the result to the confining
// stress, which for kCompaction is the compaction itself.
#pragma once

#include "kernel/engine.h"
#include "kernel/protocol/cylindrical_sample.h"

namespace triaxcal::kernel {

// Radius expansion: a jittered lattice filling the vessel, spheres grown to size at fixed walls
// with the engine's friction, then settled.
void GrowByRadiusExpansion(const SampleOptions& options, const LinearContactParams& wall_contact,
                           Engine* engine, SampleReport* report);

// A loose cloud for servo compaction: the spheres (DrawSampleRadii) placed one by one at
// random, without overlaps, in the specimen's vessel scaled alike in diameter and height to
// `cloud_porosity` (random sequential addition; largest spheres first, so that the last, small
// ones still find room). The walls stand at the enlarged vessel.
void PlaceLooseCloud(const SampleOptions& options, const LinearContactParams& wall_contact,
                     Engine* engine);

// PFC's `ball distribute`: the spheres for the nominal porosity placed at random in the vessel
// (centres at least a radius inside every wall), overlaps allowed, then relaxed at fixed walls
// with velocities zeroed every calm_interval steps until the largest overlap is below
// relax_overlap_fraction x the smallest radius (or relax_steps). report->settle_steps gets the
// relaxation steps.
void DistributeAndRelax(const SampleOptions& options, const LinearContactParams& wall_contact,
                        Engine* engine, SampleReport* report);

// Zeroes every particle's velocity and spin.
void StopAllMotion(Engine* engine);

}  // namespace triaxcal::kernel
