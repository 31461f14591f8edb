mod candide3;
mod corpus;
