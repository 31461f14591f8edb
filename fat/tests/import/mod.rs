mod candide3;
mod corpus;
mod morphfaces;
mod obj_fdp;
mod xface;
