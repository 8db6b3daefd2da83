//! funnel-core: the modelling core of funnelgen (bring-up).
