mod candide3;
mod declared_counts;
mod morphfaces;
mod obj_fdp;
mod round_trip;
mod unknown_points;
mod xface;
