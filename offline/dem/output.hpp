// Run outputs: CSV tables for data and VTK PolyData series for ParaView.
//   discs.csv     step,time_s,id,x,y,vx,vy,omega,fx,fy,moment,theta  (fx..moment: contacts)
//   walls.csv     step,time_s,id,fx,fy,moment,f1x,f1y,f2x,f2y,contacts,x1,y1,x2,y2
//   energy.csv    step,time_s,kinetic,strain,friction,viscous,local_damping,gravity_work,
//                 boundary_work,balance
//   contacts.csv  i,j,fn,fs,kind,cx,cy   (at the end; kind = disc | wall, j = wall id)
//   bonds.csv     step,time_s,a,b,state,fn,fs,moment,sigma,tau,grain   (scenes with bonds)
//   bond_breaks.csv step,time_s,a,b,mode,x,y,grain,sigma,tau,fn,fs,moment,bending_share
//                 (every break event; bending_share = |M| R / I over sigma: ~1 bending, ~0 pull-out)
//   clumps.csv    step,time_s,id,members,mass,inertia,x,y,theta,vx,vy,omega  (scenes with clumps;
//                 computed union mass (kg/m), inertia (kg m^2/m), centroid, synchronous velocity)
//   servo.csv     step,time_s,wall,target_pa,measured_pa,velocity,displacement  (servos)
//   stress.csv    step,time_s,region,sxx,syy,sxy,syx  (Love-Weber, compression positive)
//   monitor.csv   step,time_s,monitor,kind,id,x,y,vx,vy,omega,fx,fy,moment  ([[monitor]] every N
//                 steps; kind disc | wall | clump; walls: midpoint, end-point velocity mean, force of
//                 the discs on the wall; velocities synchronous)
//   vtk/discs.pvd, vtk/contacts.pvd, vtk/walls.pvd and their per-step .vtp files
#pragma once

#include <string>

#include "common/csv.hpp"
#include "common/vtk.hpp"
#include "dem/scene.hpp"
#include "dem/world.hpp"

namespace ts::dem {

class OutputWriter {
 public:
  // resume_step >= 0: a resumed run; the rows after that step are dropped and the files
  // appended to, the ParaView series keep their frames up to resume_time, and the bond-break
  // events already in the world are taken as written.
  // csv = false: ParaView frames only (the coupled model writes its own CSVs); no CSV is created.
  OutputWriter(const std::string& dir, bool vtk, bool bonds = false, bool servos = false,
               std::vector<MeasureRegion> measures = {}, std::int64_t resume_step = -1,
               double resume_time = 0.0, std::size_t events_written = 0, bool clumps = false, bool csv = true);
  void write_step(const World& w);          // discs, walls, energy rows (none without CSVs)
  void write_vtk(const World& w);           // one ParaView frame
  void write_contacts(const World& w);      // contacts.csv
  void set_monitors(std::vector<Monitor> monitors);  // before the first step
  void write_monitors(const World& w);      // the monitors due at this step
  // Bond-break events not yet written (they are otherwise written at output steps). Called
  // before every checkpoint, which takes every event so far as written.
  void write_events(const World& w) { if (breaks_.is_open()) write_breaks(w); }
  void flush();

 private:
  std::string dir_;
  bool vtk_;
  bool bonds_out_;  // the world has bonds: bond CSVs and frames
  io::CsvWriter discs_, walls_, energy_, bonds_, breaks_, servo_, stress_, clumps_, monitor_;
  std::vector<Monitor> monitors_;
  bool resume_ = false;
  std::int64_t resume_step_ = -1;
  std::vector<MeasureRegion> measures_;
  io::PvdSeries discs_pvd_, contacts_pvd_, walls_pvd_, bonds_pvd_, breaks_pvd_;
  std::size_t events_written_ = 0;
  void write_breaks(const World& w);
  void write_bonds_vtk(const World& w, const std::string& stem);
};

}  // namespace ts::dem
