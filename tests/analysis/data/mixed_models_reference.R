# The R numbers pinned in tests/analysis/test_mixed.py. Run from the repository root:
#   Rscript tests/analysis/data/mixed_models_reference.R
# Data: mixed_ratings.csv (simulate_study(30, seed = 7) ratings, plus valence_anim = valence +
# an animation effect drawn with numpy default_rng(15), SD 0.06) and mixed_godspeed_medians.csv
# (analysis.godspeed.medians of the same study). R 4.x, ordinal 2022.11.16, lme4 1.1.31.
suppressMessages({library(ordinal); library(lme4); library(lmerTest); library(emmeans); library(car)})
options(digits = 15)
dir <- "tests/analysis/data"
d <- read.csv(file.path(dir, "mixed_ratings.csv"))
d$v_cond <- factor(d$v_cond, levels = c("negative", "neutral", "positive"))
d$a_cond <- factor(d$a_cond, levels = c("low", "medium", "high"))
d$participant <- factor(d$participant)
d$animation <- factor(d$animation)
# clmm's default optimiser (nlminb) stops at |gradient| ~ 1e-3 on these data, and its inner Newton
# loop for the conditional modes at |gradient| < 1e-4 (gradTol), which moves the Laplace
# logLik by ~5e-5; ucminf with tight tolerances and gradTol = 1e-12 reaches the optimum (a
# of the approximation), so the pinned numbers are the optimum's.
ctrl <- clmm.control(method = "ucminf", grtol = 1e-12, xtol = 1e-14, maxeval = 10000, gradTol = 1e-12)
# On the animacy medians (sigma 2.7, nine levels) the inner loop's line search fails below
# gradTol = 1e-6 and its numerical Hessian turns noisy (SEs move by 1e-4): 1e-6 there.
ctrl_g <- clmm.control(method = "ucminf", grtol = 1e-12, xtol = 1e-14, maxeval = 10000, gradTol = 1e-6)
show <- function(m) {
  print(coef(summary(m))[, 1:2], digits = 15)
  cat("sd", format(sqrt(as.numeric(VarCorr(m)[[1]])), digits = 15),
      "logLik", format(as.numeric(logLik(m)), digits = 15), "maxgrad", max(abs(m$gradient)), "\n")
}
for (q in c(1, 10)) {
  d$y <- factor(d$attention, ordered = TRUE)
  m <- clmm(y ~ v_cond + a_cond + (1 | participant), data = d, link = "logit", nAGQ = q, control = ctrl)
  cat("==== clmm attention nAGQ", q, "\n"); show(m)
  print(summary(emmeans(m, pairwise ~ v_cond, adjust = "tukey"))$contrasts, digits = 12)
}
g <- read.csv(file.path(dir, "mixed_godspeed_medians.csv"))
g$group <- factor(g$group, levels = c("designed_pre", "generated_pre", "designed_post", "generated_post"))
for (q in c(1, 10)) {
  x <- g[g$scale == "animacy", ]
  x$y <- factor(x$median, levels = sort(unique(x$median)), ordered = TRUE)
  m <- clmm(y ~ group + (1 | participant), data = x, link = "logit", nAGQ = q, control = ctrl_g)
  cat("==== clmm animacy nAGQ", q, "\n"); show(m)
  print(summary(emmeans(m, pairwise ~ group, adjust = "tukey"))$contrasts, digits = 12)
}
for (dv in c("valence_anim", "valence")) {
  d$rating <- d[[dv]]
  m <- lmerTest::lmer(rating ~ v_cond * a_cond + (1 | participant) + (1 | animation), data = d,
                      REML = TRUE, control = lmerControl(optimizer = "bobyqa"))
  cat("==== lmer", dv, "\n")
  print(coef(summary(m))[, 1:3], digits = 15)
  print(as.data.frame(VarCorr(m))[, c("grp", "vcov")], digits = 15)
  cat("REMLcrit", format(REMLcrit(m), digits = 15), "\n")
}
for (dv in c("valence", "arousal")) {
  # what rstatix::anova_test(cell_means, dv, wid = participant, within = c(v_cond, a_cond)) calls
  cm <- aggregate(d[[dv]], list(participant = d$participant, v_cond = d$v_cond, a_cond = d$a_cond), mean)
  wide <- tapply(cm$x, list(cm$participant, interaction(cm$v_cond, cm$a_cond)), mean)
  idata <- expand.grid(v_cond = levels(d$v_cond), a_cond = levels(d$a_cond))
  s <- summary(Anova(lm(wide ~ 1), idata = idata, idesign = ~ v_cond * a_cond, type = 3), multivariate = FALSE)
  cat("==== anova2", dv, "\n")
  print(unclass(s$univariate.tests), digits = 15)
  print(unclass(s$sphericity.tests), digits = 15)
  print(unclass(s$pval.adjustments)[, 1:3], digits = 15)
}
for (s in c("anthropomorphism", "animacy")) {
  x <- g[g$scale == s, ]
  w <- reshape(x[, c("participant", "group", "median")], idvar = "participant", timevar = "group", direction = "wide")
  dd <- w$median.generated_pre - w$median.designed_pre
  cat("==== tost", s, "pre\n")
  for (r in list(t.test(dd, mu = -0.5, alternative = "greater"), t.test(dd, mu = 0.5, alternative = "less"),
                 t.test(dd, conf.level = 0.9), t.test(dd)))
    cat(format(c(r$statistic, r$p.value, r$conf.int), digits = 15), "\n")
}
