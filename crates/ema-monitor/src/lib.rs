//! MON-lane position-tracking monitors (PTMs) of Di Rito and Schettini (2018).
#![no_std]
