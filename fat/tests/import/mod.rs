mod candide3;
mod corpus;
mod morphfaces;
mod obj_fdp;
mod round_trip;
mod xface;
