mod candide3;
mod corpus;
mod obj_fdp;
mod xface;
